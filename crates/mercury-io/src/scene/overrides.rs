//! `--set KEY=VALUE`: scene keys overridden from the command line.
//!
//! `KEY` is a dotted path into the scene file: `tmax`, `domain.max`,
//! `species.grain.friction.coefficient` (an array of tables, `[[species]]`, is entered by the
//! `name` of an element or by its index, `species.0` or `species[0]`), `wall[2].position`.
//! `VALUE` is a TOML value (`0.3`, `[0, 0, -9.81]`, `"auto"`, `{ law = "sliding", coefficient
//! = 0.3 }`); a bare word that is not one (`auto`, `forest-ruth`) is taken as a string, so
//! the shell needs no quotes for names. The value replaces the file's (a missing key, or a
//! missing table on the way, is added), and the scene is then checked exactly as if the file
//! said so: an error in an overridden value names the override instead of a line.

use std::fmt;

use toml_edit::{DocumentMut, Item, Table, TableLike, Value};

use super::locate::{FieldPath, Seg};

/// One `KEY=VALUE` override, as typed and as resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// The argument as given (`species.grain.friction.coefficient=0.3`).
    pub text: String,
    /// The key, as given.
    pub key: String,
    /// The value, as given.
    pub value: String,
    /// Where it lands in the file (`species[0].friction.coefficient`), once applied.
    pub path: FieldPath,
}

impl fmt::Display for Override {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

impl Override {
    /// Splits `KEY=VALUE` at the first `=`; a missing `=`, an empty key or an empty value is
    /// an error saying what is expected.
    pub fn parse(text: &str) -> Result<Self, String> {
        let Some((key, value)) = text.split_once('=') else {
            return Err(format!(
                "--set {text}: expected KEY=VALUE (for example species.grain.friction.coefficient=0.3)"
            ));
        };
        let (key, value) = (key.trim(), value.trim());
        if key.is_empty() {
            return Err(format!("--set {text}: the key before '=' is empty"));
        }
        if value.is_empty() {
            return Err(format!("--set {text}: the value after '=' is empty"));
        }
        Ok(Self { text: text.to_string(), key: key.to_string(), value: value.to_string(), path: FieldPath::root() })
    }
}

/// A step of a key as typed: a name, or `[i]`.
#[derive(Debug, Clone, PartialEq)]
enum Step {
    Name(String),
    Index(usize),
}

/// `species.grain.friction`, `wall[2].position`, `species.0.density` -> steps.
fn steps(key: &str) -> Result<Vec<Step>, String> {
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if name.is_empty() && out.is_empty() {
            return Err(format!("`{key}`: a key starts with a name"));
        }
        if !name.is_empty() {
            out.push(Step::Name(name.to_string()));
        } else if rest.is_empty() {
            return Err(format!("`{key}`: empty part between dots"));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let Some((inner, after)) = r.split_once(']') else {
                return Err(format!("`{key}`: '[' without ']'"));
            };
            let i = inner
                .trim()
                .parse::<usize>()
                .map_err(|_| format!("`{key}`: expected an index in [..], got `{inner}`"))?;
            out.push(Step::Index(i));
            rest = after;
        }
        if !rest.is_empty() {
            return Err(format!("`{key}`: unexpected `{rest}` after ']'"));
        }
    }
    Ok(out)
}

/// The value of an override: TOML, or a bare word taken as a string.
fn parse_value(text: &str) -> Result<Value, String> {
    if let Ok(doc) = format!("v = {text}").parse::<DocumentMut>()
        && let Some(v) = doc.get("v").and_then(Item::as_value)
        && doc.len() == 1
    {
        let mut v = v.clone();
        v.decor_mut().clear();
        return Ok(v);
    }
    let bare = text.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '+'));
    if bare {
        return Ok(Value::from(text));
    }
    Err(format!("`{text}` is not a TOML value (a number, a string in quotes, [a, b], {{ key = value }})"))
}

/// Applies the overrides in order to the scene text and returns the new text; each
/// override's [`Override::path`] is filled in. `text` must be valid TOML (the caller parses it
/// first, so its own errors keep their lines).
pub fn apply(text: &str, overrides: &mut [Override]) -> Result<String, (usize, String)> {
    let mut doc = text.parse::<DocumentMut>().map_err(|e| (usize::MAX, e.to_string()))?;
    for (k, o) in overrides.iter_mut().enumerate() {
        let steps = steps(&o.key).map_err(|e| (k, e))?;
        let value = parse_value(&o.value).map_err(|e| (k, e))?;
        let mut path = FieldPath::root();
        set_in_table(doc.as_table_mut(), &steps, value, &mut path).map_err(|e| (k, e))?;
        o.path = path;
    }
    Ok(doc.to_string())
}

/// An element of an array of tables by `[i]`, `.i` or its `name`.
fn pick(len: usize, step: &Step, names: impl Fn(usize) -> Option<String>, at: &FieldPath) -> Result<usize, String> {
    match step {
        Step::Index(i) if *i < len => Ok(*i),
        Step::Index(i) => Err(format!("{at} has {len} entries, no [{i}]")),
        Step::Name(n) => {
            if let Ok(i) = n.parse::<usize>() {
                return pick(len, &Step::Index(i), names, at);
            }
            (0..len).find(|&i| names(i).as_deref() == Some(n.as_str())).ok_or_else(|| {
                let known: Vec<String> = (0..len).filter_map(&names).map(|s| format!("`{s}`")).collect();
                if known.is_empty() {
                    format!("{at} has no entry named `{n}` (its entries have no names: use {at}[0], ...)")
                } else {
                    format!("{at} has no entry named `{n}`; its names are {}", known.join(", "))
                }
            })
        }
    }
}

fn name_of(t: &dyn TableLike) -> Option<String> {
    t.get("name").and_then(Item::as_str).map(str::to_string)
}

fn set_in_table(t: &mut dyn TableLike, steps: &[Step], value: Value, path: &mut FieldPath) -> Result<(), String> {
    let (first, rest) = steps.split_first().ok_or_else(|| "empty key".to_string())?;
    let Step::Name(key) = first else {
        return Err(format!("{path} is a table: expected a key, not an index"));
    };
    path.0.push(Seg::Key(key.clone()));
    if rest.is_empty() {
        let item = Item::Value(value);
        match t.get_mut(key) {
            Some(Item::ArrayOfTables(_)) => {
                return Err(format!("{path} is a list of tables ([[{key}]]): set one of its keys"));
            }
            Some(slot) => *slot = item,
            None => {
                t.insert(key, item);
            }
        }
        return Ok(());
    }
    if t.get(key).is_none() {
        // A missing table on the way: an inline one, so that the text stays one line.
        t.insert(key, Item::Value(Value::InlineTable(Default::default())));
    }
    let Some(item) = t.get_mut(key) else { return Err(format!("{path}: cannot be created")) };
    set_in_item(item, rest, value, path)
}

fn set_in_item(item: &mut Item, steps: &[Step], value: Value, path: &mut FieldPath) -> Result<(), String> {
    match item {
        Item::ArrayOfTables(a) => {
            let at = path.clone();
            let i = pick(a.len(), &steps[0], |i| a.get(i).and_then(|t| name_of(t)), &at)?;
            path.0.push(Seg::Index(i));
            let table: &mut Table = a.get_mut(i).ok_or_else(|| format!("{at}[{i}] is missing"))?;
            if steps.len() == 1 {
                return Err(format!("{path} is a whole [[{}]] entry: set one of its keys", key_name(&at)));
            }
            set_in_table(table, &steps[1..], value, path)
        }
        Item::Table(t) => set_in_table(t, steps, value, path),
        Item::Value(v) => set_in_value(v, steps, value, path),
        Item::None => Err(format!("{path} is empty")),
    }
}

fn set_in_value(v: &mut Value, steps: &[Step], value: Value, path: &mut FieldPath) -> Result<(), String> {
    match v {
        Value::InlineTable(t) => set_in_table(t, steps, value, path),
        Value::Array(a) => {
            let at = path.clone();
            let i =
                pick(a.len(), &steps[0], |i| a.get(i).and_then(Value::as_inline_table).and_then(|t| name_of(t)), &at)?;
            path.0.push(Seg::Index(i));
            let slot = a.get_mut(i).ok_or_else(|| format!("{at}[{i}] is missing"))?;
            if steps.len() == 1 {
                let decor = slot.decor().clone();
                *slot = value;
                *slot.decor_mut() = decor;
                Ok(())
            } else {
                set_in_value(slot, &steps[1..], value, path)
            }
        }
        _ => Err(format!("{path} is a single value, it has no `{}`", show(&steps[0]))),
    }
}

fn key_name(p: &FieldPath) -> String {
    match p.0.last() {
        Some(Seg::Key(k)) => k.clone(),
        _ => p.to_string(),
    }
}

fn show(s: &Step) -> String {
    match s {
        Step::Name(n) => n.clone(),
        Step::Index(i) => format!("[{i}]"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"a\"\ntmax = 1\n[domain]\nmin = [0, 0, 0]\n\n[[species]]\nname = \"glass\"\nfriction = { law = \"sliding\", coefficient = 0.5 }\n\n[[species]]\nname = \"steel\"\ndensity = 2\n\n[[wall]]\nkind = \"infinite\"\nposition = 0\n";

    fn run(sets: &[&str]) -> Result<(String, Vec<String>), String> {
        let mut o: Vec<Override> = sets.iter().map(|s| Override::parse(s)).collect::<Result<_, _>>()?;
        let text = apply(TEXT, &mut o).map_err(|(_, e)| e)?;
        Ok((text, o.iter().map(|o| o.path.to_string()).collect()))
    }

    #[test]
    fn keys_by_name_index_and_dots() {
        let (t, p) =
            run(&["species.steel.density=3", "species[0].friction.coefficient=0.3", "wall.0.position=-1"]).unwrap();
        assert_eq!(p, ["species[1].density", "species[0].friction.coefficient", "wall[0].position"]);
        assert!(t.contains("density = 3\n"), "{t}");
        assert!(t.contains("coefficient = 0.3 }"), "{t}");
        assert!(t.contains("position = -1\n"), "{t}");
        // Everything else, comments and lines included, stays as it was.
        assert_eq!(t.lines().count(), TEXT.lines().count());
    }

    #[test]
    fn new_keys_values_and_bare_words() {
        let (t, p) =
            run(&["integrator=forest-ruth", "time_step=auto", "domain.max=[1, 2, 3]", "profile.axis=z"]).unwrap();
        assert_eq!(p, ["integrator", "time_step", "domain.max", "profile.axis"]);
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["integrator"].as_str(), Some("forest-ruth"));
        assert_eq!(v["time_step"].as_str(), Some("auto"));
        assert_eq!(v["domain"]["max"].as_array().map(|a| a.len()), Some(3));
        assert_eq!(v["profile"]["axis"].as_str(), Some("z"));
        let (t, _) = run(&["species.glass.rolling={ stiffness = 1, coefficient = 0.1 }"]).unwrap();
        let v: toml::Table = toml::from_str(&t).unwrap();
        assert_eq!(v["species"][0]["rolling"]["coefficient"].as_float(), Some(0.1));
    }

    #[test]
    fn mistakes_say_what_is_expected() {
        let e = |s: &str| run(&[s]).unwrap_err();
        assert!(e("tmax").contains("expected KEY=VALUE"), "{}", e("tmax"));
        assert!(e("=1").contains("key before '=' is empty"));
        assert!(e("tmax=").contains("value after '=' is empty"));
        assert_eq!(e("species.sand.density=1"), "species has no entry named `sand`; its names are `glass`, `steel`");
        assert_eq!(e("species[5].density=1"), "species has 2 entries, no [5]");
        assert_eq!(e("tmax.x=1"), "tmax is a single value, it has no `x`");
        assert_eq!(e("species=1"), "species is a list of tables ([[species]]): set one of its keys");
        assert_eq!(e("species[0]=1"), "species[0] is a whole [[species]] entry: set one of its keys");
        assert!(e("tmax=[1, 2").contains("is not a TOML value"), "{}", e("tmax=[1, 2"));
        assert!(e("wall[x].position=1").contains("expected an index"));
    }
}

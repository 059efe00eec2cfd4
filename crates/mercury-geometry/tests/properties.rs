//! Property tests of the wall geometry against independent computations.

use mercury_geometry::{
    AxisymmetricIntersectionOfWalls, DVec2, DVec3, InfiniteWall, IntersectionOfWalls, Profile, Wall, WallMotion,
};
use proptest::prelude::*;

fn unit_cube() -> IntersectionOfWalls {
    IntersectionOfWalls::cuboid(DVec3::ZERO, DVec3::ONE).unwrap()
}

/// A random unit vector from two uniform numbers.
fn unit(u: f64, v: f64) -> DVec3 {
    let z = 2.0 * u - 1.0;
    let phi = std::f64::consts::TAU * v;
    let s = (1.0 - z * z).sqrt();
    DVec3::new(s * phi.cos(), s * phi.sin(), z)
}

fn unit_strategy() -> impl Strategy<Value = DVec3> {
    (0.0..1.0f64, 0.0..1.0f64).prop_map(|(u, v)| unit(u, v))
}

/// Central finite-difference gradient of a distance field.
fn gradient(f: &dyn Fn(DVec3) -> f64, x: DVec3, h: f64) -> DVec3 {
    let d = |e: DVec3| (f(x + e * h) - f(x - e * h)) / (2.0 * h);
    DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z))
}

/// Checks a path: the signed distance changes by at most the step (it is 1-Lipschitz, so
/// continuous), the normal has unit length, and outside (where the distance is smooth) the
/// normal is minus the gradient of the distance. Central differences with h = 1e-7 are
/// accurate to h / (4 d) where the stencil straddles a face/edge boundary (the second
/// derivative jumps by 1/d there) and to ~1e-9 from rounding, so with d >= 0.02 a tolerance
/// of 1e-5 tests the normal to that accuracy.
fn check_path(shape: &dyn Fn(DVec3) -> (f64, DVec3), path: &[DVec3]) -> Result<(), TestCaseError> {
    let dist = |x: DVec3| shape(x).0;
    let mut prev: Option<(DVec3, f64)> = None;
    for &x in path {
        let (d, n) = shape(x);
        prop_assert!((n.length() - 1.0).abs() < 1e-14, "normal {n} at {x}");
        if let Some((px, pd)) = prev {
            let step = (x - px).length();
            prop_assert!((d - pd).abs() <= step + 1e-13, "jump {} over step {step} at {x}", (d - pd).abs());
        }
        if d > 0.02 {
            let g = gradient(&dist, x, 1e-7);
            prop_assert!((g + n).length() < 1e-5, "gradient {g} vs normal {n} at {x}");
        }
        prev = Some((x, d));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A sphere rolled around the cube's corner (1, 1, 1) on a random circle sees a continuous
    /// distance whose gradient is the normal.
    #[test]
    fn rolling_around_a_cube_corner(a in unit_strategy(), b0 in unit_strategy(), r in 0.05..0.45f64) {
        let b = (b0 - a * a.dot(b0)).normalize_or_zero();
        prop_assume!(b.length() > 0.5);
        let cube = unit_cube();
        let corner = DVec3::ONE;
        let n = 4000;
        let path: Vec<DVec3> = (0..=n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                corner + (a * t.cos() + b * t.sin()) * r
            })
            .collect();
        let shape = |x: DVec3| {
            let c = cube.contact(x, f64::INFINITY).unwrap();
            (c.distance, c.normal)
        };
        check_path(&shape, &path)?;
    }

    /// Around the edge x = 1, z = 1 the distance is known in closed form on every quadrant
    /// (away from the faces y = 0 and y = 1: inside, the depth r/sqrt(2) at most stays below
    /// their depth of 0.35 at least).
    #[test]
    fn rolling_around_a_cube_edge(r in 0.01..0.45f64, y in 0.35..0.65f64) {
        let cube = unit_cube();
        let n = 2000;
        let mut path = Vec::with_capacity(n + 1);
        for i in 0..=n {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let (c, s) = (t.cos(), t.sin());
            let x = DVec3::new(1.0 + r * c, y, 1.0 + r * s);
            let expected = if c >= 0.0 && s >= 0.0 {
                r // the edge
            } else if c < 0.0 && s >= 0.0 {
                r * s // above the top face
            } else if c >= 0.0 && s < 0.0 {
                r * c // beside the face x = 1
            } else {
                -(r * s.abs()).min(r * c.abs()) // inside, below the nearer face
            };
            let got = cube.distance(x);
            prop_assert!((got - expected).abs() < 1e-14, "at angle {t}: {got} vs {expected}");
            path.push(x);
        }
        let shape = |x: DVec3| {
            let c = cube.contact(x, f64::INFINITY).unwrap();
            (c.distance, c.normal)
        };
        check_path(&shape, &path)?;
    }

    /// Random convex polyhedra: the exact closest point agrees with an independent solution of
    /// the projection problem (enumerate active sets of up to three constraints and keep the
    /// one satisfying the KKT conditions).
    #[test]
    fn random_polyhedra_match_the_kkt_projection(
        normals in prop::collection::vec((unit_strategy(), 0.3..1.5f64), 3..9),
        queries in prop::collection::vec((-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64), 32),
    ) {
        // Solid { m . x <= h } for the random planes plus a bounding box |x_i| <= 2.
        let mut cons: Vec<(DVec3, f64)> = normals;
        for a in [DVec3::X, DVec3::Y, DVec3::Z] {
            cons.push((a, 2.0));
            cons.push((-a, 2.0));
        }
        let planes = cons.iter().map(|&(m, h)| InfiniteWall::new(-m, -h).unwrap());
        let poly = IntersectionOfWalls::from_planes(planes).unwrap();
        for (x, y, z) in queries {
            let x = DVec3::new(x, y, z);
            let c = poly.contact(x, f64::INFINITY).unwrap();
            let worst = mercury_check::max_from(f64::NEG_INFINITY, cons.iter().map(|&(m, h)| m.dot(x) - h));
            if worst <= 0.0 {
                // Inside: the depth below the nearest face.
                prop_assert!((c.distance - worst).abs() < 1e-14);
                continue;
            }
            let (d, y) = kkt_projection(&cons, x);
            prop_assert!((c.distance - d).abs() < 1e-11, "{} vs {d} at {x}", c.distance);
            let n = (y - x) / d;
            prop_assert!((c.normal - n).length() < 1e-8 / d.min(1.0), "{} vs {n} at {x}", c.normal);
        }
    }

    /// A cylinder of radius R: distance |R - rho| (signed: positive on the particles' side),
    /// normal radial, for any axis and origin.
    #[test]
    fn cylinders(axis in unit_strategy(), ox in -1.0..1.0f64, r in 0.1..2.0f64,
                 pts in prop::collection::vec((-3.0..3.0f64, -3.0..3.0f64, -3.0..3.0f64), 32)) {
        let origin = DVec3::new(ox, 0.5 * ox, -ox);
        let outer = AxisymmetricIntersectionOfWalls::outer_cylinder(origin, axis, r).unwrap();
        let inner = AxisymmetricIntersectionOfWalls::inner_cylinder(origin, axis, r).unwrap();
        for (a, b, c) in pts {
            let x = DVec3::new(a, b, c);
            let w = x - origin;
            let radial = w - axis * w.dot(axis);
            let rho = radial.length();
            prop_assume!(rho > 1e-6);
            let e = radial / rho;
            let k = outer.contact(x, f64::INFINITY).unwrap();
            prop_assert!((k.distance - (r - rho)).abs() < 1e-14 * (1.0 + rho), "{} vs {}", k.distance, r - rho);
            prop_assert!((k.normal - e).length() < 1e-14);
            let k = inner.contact(x, f64::INFINITY).unwrap();
            prop_assert!((k.distance - (rho - r)).abs() < 1e-14 * (1.0 + rho));
            prop_assert!((k.normal + e).length() < 1e-14);
        }
    }

    /// A solid cone: the distance equals the 2D distance to its triangular profile, computed
    /// here by hand, and (unsigned) the distance to the 3D surface found by brute force over
    /// the angle around the axis.
    #[test]
    fn cones(axis in unit_strategy(), radius in 0.2..2.0f64, height in prop_oneof![-2.0..-0.2f64, 0.2..2.0f64],
             pts in prop::collection::vec((0.0..3.0f64, -3.0..3.0f64, 0.0..1.0f64), 12)) {
        let origin = DVec3::new(0.3, -0.2, 0.1);
        let cone = AxisymmetricIntersectionOfWalls::cone(origin, axis, radius, height).unwrap();
        let e1 = axis.any_orthonormal_vector();
        let e2 = axis.cross(e1);
        let apex = DVec2::new(0.0, height);
        let rim = DVec2::new(radius, 0.0);
        for (rho, z, phi) in pts {
            let phi = std::f64::consts::TAU * phi;
            let radial = e1 * phi.cos() + e2 * phi.sin();
            let x = origin + axis * z + radial * rho;
            let q = DVec2::new(rho, z);
            // 2D: distance to the two real sides (base and slant), sign from the triangle test.
            let d_base = seg_dist2(q, DVec2::ZERO, rim);
            let d_slant = seg_dist2(q, rim, apex);
            let inside = z * height.signum() >= 0.0 && (rho / radius + z / height) <= 1.0;
            let expected = if inside { -d_base.min(d_slant) } else { d_base.min(d_slant) };
            let got = cone.distance(x);
            prop_assert!((got - expected).abs() < 1e-13, "{got} vs {expected} at (r, z) = {q}");
            // 3D brute force over the angle of the generators.
            let brute = brute_force_cone(x, origin, axis, e1, e2, radius, height);
            prop_assert!((got.abs() - brute).abs() < 1e-9, "{got} vs brute {brute}");
        }
    }

    /// The hourglass neck (anchor 5.4): the open prism (0.05, 0.35) -> (0.025, 0.30) ->
    /// (0.05, 0.25) revolved about z through (0.05, 0.05). Its boundary is two rays from the
    /// tip; the distance is the distance to those rays, negative inside the wall.
    #[test]
    fn hourglass_neck(rho in 0.0..0.1f64, z in 0.15..0.45f64, phi in 0.0..1.0f64) {
        let centre = DVec3::new(0.05, 0.05, 0.0);
        let profile = Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)])
            .unwrap();
        let neck = AxisymmetricIntersectionOfWalls::new(centre, DVec3::Z, profile).unwrap();
        let phi = std::f64::consts::TAU * phi;
        let x = centre + DVec3::new(rho * phi.cos(), rho * phi.sin(), z);
        let tip = DVec2::new(0.025, 0.30);
        let up = DVec2::new(0.025, 0.05).normalize();
        let down = DVec2::new(0.025, -0.05).normalize();
        let q = DVec2::new(rho, z);
        let ray = |d: DVec2| (q - (tip + d * (q - tip).dot(d).max(0.0))).length();
        let dist = ray(up).min(ray(down));
        // Inside the wall (larger r): right of the upward ray, left of the downward one.
        let inside = (q - tip).perp_dot(up) >= 0.0 && (q - tip).perp_dot(down) <= 0.0;
        let expected = if inside { -dist } else { dist };
        let got = neck.distance(x);
        prop_assert!((got - expected).abs() < 1e-14, "{got} vs {expected} at (r, z) = {q}");
    }

    /// Prescribed motion: after n steps the wall is where the prescribed function puts it and
    /// moves with its derivative; set_time agrees with advancing step by step.
    #[test]
    fn prescribed_motion(amp in unit_strategy(), a in 0.01..0.2f64, omega in 0.5..50.0f64, phase in -3.0..3.0f64,
                         dt in 1e-5..1e-3f64, n in 1usize..2000, v in unit_strategy(), start in 0.0..0.5f64,
                         len in 0.0..0.5f64) {
        let x = DVec3::new(0.3, 1.7, 0.4);
        let motions = [
            WallMotion::Oscillation { amplitude: amp * a, angular_frequency: omega, phase },
            WallMotion::Linear { velocity: v * 0.7, start, end: Some(start + len) },
            WallMotion::Linear { velocity: v * 0.7, start, end: None },
        ];
        for motion in motions {
            let shapes: [Wall; 3] = [
                Wall::new(unit_cube()).unwrap(),
                Wall::infinite(DVec3::new(1.0, 1.0, 1.0), 0.5).unwrap(),
                Wall::new(AxisymmetricIntersectionOfWalls::cone(DVec3::ZERO, DVec3::Y, 1.0, 1.5).unwrap()).unwrap(),
            ];
            for wall in shapes {
                let reference = wall.shape.clone();
                let mut w = wall.with_motion(motion).unwrap();
                let mut jumped = w.clone();
                let mut t = 0.0;
                for _ in 0..n {
                    w.advance(dt);
                    t += dt;
                }
                jumped.set_time(t);
                prop_assert_eq!(w.time(), t);
                let shift = motion.displacement(t).unwrap() - motion.displacement(0.0).unwrap();
                let expected = reference.distance(x - shift);
                // n translations, each rounded to an ulp of coordinates of order one.
                let tol = 1e-15 * (n as f64 + 10.0);
                prop_assert!((w.shape.distance(x) - expected).abs() < tol, "{} vs {expected}", w.shape.distance(x));
                prop_assert!((jumped.shape.distance(x) - expected).abs() < 1e-14);
                prop_assert_eq!(w.velocity, motion.velocity(t).unwrap());
                prop_assert_eq!(w.velocity_at(x), w.velocity);
            }
        }
    }
}

/// Distance from `q` to the segment `[a, b]`.
fn seg_dist2(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let e = b - a;
    let t = ((q - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
    (q - (a + e * t)).length()
}

fn seg_dist3(x: DVec3, a: DVec3, b: DVec3) -> f64 {
    let e = b - a;
    let t = ((x - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
    (x - (a + e * t)).length()
}

/// Distance to the cone's surface: the minimum over the angle phi of the distance to the two
/// generator segments (apex to rim, base centre to rim) at phi, by sampling and golden-section
/// refinement.
fn brute_force_cone(x: DVec3, o: DVec3, axis: DVec3, e1: DVec3, e2: DVec3, radius: f64, height: f64) -> f64 {
    let apex = o + axis * height;
    let f = |phi: f64| {
        let rim = o + (e1 * phi.cos() + e2 * phi.sin()) * radius;
        seg_dist3(x, apex, rim).min(seg_dist3(x, o, rim))
    };
    let n = 3600;
    let step = std::f64::consts::TAU / n as f64;
    let best = (0..n).map(|i| i as f64 * step).min_by(|a, b| f(*a).total_cmp(&f(*b))).unwrap();
    let (mut lo, mut hi) = (best - step, best + step);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if f(m1) < f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(f(best))
}

/// The projection of `x` on `{ y : m_k . y <= h_k }` by enumerating active sets of one to
/// three constraints: solve the equality-constrained problem, keep candidates with
/// non-negative multipliers that satisfy every constraint (the KKT conditions, which the
/// projection satisfies and no other point does). Returns the distance and the projection.
fn kkt_projection(cons: &[(DVec3, f64)], x: DVec3) -> (f64, DVec3) {
    let n = cons.len();
    let mut best: Option<(f64, DVec3)> = None;
    let mut consider = |act: &[usize]| {
        let k = act.len();
        // Gram matrix G = M M^T and right-hand side M x - h.
        let mut g = [[0.0f64; 3]; 3];
        let mut rhs = [0.0f64; 3];
        for i in 0..k {
            for j in 0..k {
                g[i][j] = cons[act[i]].0.dot(cons[act[j]].0);
            }
            rhs[i] = cons[act[i]].0.dot(x) - cons[act[i]].1;
        }
        let Some(lambda) = solve(&g, &rhs, k) else { return };
        if lambda[..k].iter().any(|&l| l < -1e-12) {
            return;
        }
        let mut y = x;
        for i in 0..k {
            y -= cons[act[i]].0 * lambda[i];
        }
        if cons.iter().any(|&(m, h)| m.dot(y) > h + 1e-10) {
            return;
        }
        let d = (y - x).length();
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, y));
        }
    };
    for a in 0..n {
        consider(&[a]);
        for b in a + 1..n {
            consider(&[a, b]);
            for c in b + 1..n {
                consider(&[a, b, c]);
            }
        }
    }
    best.expect("the projection satisfies the KKT conditions")
}

/// Solves the k x k system (k <= 3) by Cramer's rule; `None` when nearly singular.
fn solve(g: &[[f64; 3]; 3], r: &[f64; 3], k: usize) -> Option<[f64; 3]> {
    match k {
        1 => (g[0][0] > 1e-12).then(|| [r[0] / g[0][0], 0.0, 0.0]),
        2 => {
            let det = g[0][0] * g[1][1] - g[0][1] * g[1][0];
            (det.abs() > 1e-12)
                .then(|| [(r[0] * g[1][1] - g[0][1] * r[1]) / det, (g[0][0] * r[1] - r[0] * g[1][0]) / det, 0.0])
        }
        _ => {
            let m = glam::DMat3::from_cols_array_2d(g).transpose();
            let det = m.determinant();
            (det.abs() > 1e-12).then(|| m.inverse() * glam::DVec3::from_array(*r)).map(|v| v.to_array())
        }
    }
}

/// Every vertex of every polygon lies on its wall's surface, for a shape of each kind.
#[test]
fn polygon_vertices_lie_on_the_surface() {
    let lo = DVec3::ZERO;
    let hi = DVec3::new(0.1, 0.1, 0.6);
    let neck = Profile::open_prism(&[DVec2::new(0.05, 0.35), DVec2::new(0.025, 0.30), DVec2::new(0.05, 0.25)]).unwrap();
    let walls = [
        Wall::infinite(DVec3::new(0.3, -1.0, 0.2), -0.02).unwrap(),
        Wall::new(IntersectionOfWalls::cuboid(DVec3::new(0.02, 0.03, 0.1), DVec3::new(0.2, 0.05, 0.15)).unwrap())
            .unwrap(),
        Wall::new(
            IntersectionOfWalls::open_prism(&[
                DVec3::new(0.0, 0.0, 0.35),
                DVec3::new(0.025, 0.0, 0.30),
                DVec3::new(0.0, 0.0, 0.25),
            ])
            .unwrap(),
        )
        .unwrap(),
        Wall::new(
            IntersectionOfWalls::prism(&[
                DVec3::new(0.01, 0.02, 0.3),
                DVec3::new(0.09, 0.04, 0.2),
                DVec3::new(0.03, 0.09, 0.1),
            ])
            .unwrap(),
        )
        .unwrap(),
        Wall::new(
            AxisymmetricIntersectionOfWalls::outer_cylinder(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, 0.05).unwrap(),
        )
        .unwrap(),
        Wall::new(AxisymmetricIntersectionOfWalls::new(DVec3::new(0.05, 0.05, 0.0), DVec3::Z, neck).unwrap()).unwrap(),
        Wall::new(
            AxisymmetricIntersectionOfWalls::cone(DVec3::new(0.05, 0.05, 0.1), DVec3::new(0.1, 0.2, 1.0), 0.03, 0.05)
                .unwrap(),
        )
        .unwrap(),
        Wall::new(
            AxisymmetricIntersectionOfWalls::funnel(
                DVec3::new(0.05, 0.05, 0.0),
                DVec3::Z,
                DVec2::new(0.01, 0.1),
                DVec2::new(0.05, 0.2),
            )
            .unwrap(),
        )
        .unwrap(),
    ];
    for (i, w) in walls.iter().enumerate() {
        let polys = w.surface_polygons(lo, hi);
        assert!(!polys.is_empty(), "wall {i}");
        for p in &polys {
            assert!(p.len() >= 3, "wall {i}: {p:?}");
            for v in p {
                let d = w.shape.distance(*v);
                assert!(d.abs() < 1e-15, "wall {i}: vertex {v} is {d} off the surface");
            }
        }
    }
}

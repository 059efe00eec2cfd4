//! Polygon helpers for `surface_polygons`: clipping by half-spaces (Sutherland-Hodgman),
//! planes cut to boxes, and clean-up of the result.

use glam::DVec3;

/// A length scale for tolerances of geometry inside the box `[lo, hi]`.
pub(crate) fn box_scale(lo: DVec3, hi: DVec3) -> f64 {
    (hi - lo).length().max(lo.abs().max_element()).max(hi.abs().max_element()).max(f64::MIN_POSITIVE)
}

/// Keeps the part of the convex polygon `poly` where `n . x >= p - tol`.
pub(crate) fn clip_keep(poly: &[DVec3], n: DVec3, p: f64, tol: f64) -> Vec<DVec3> {
    let mut out = Vec::with_capacity(poly.len() + 1);
    let k = poly.len();
    for i in 0..k {
        let a = poly[i];
        let b = poly[(i + 1) % k];
        let (sa, sb) = (n.dot(a) - p, n.dot(b) - p);
        let (ina, inb) = (sa >= -tol, sb >= -tol);
        if ina {
            out.push(a);
        }
        if ina != inb {
            // Strictly on opposite sides of the tolerance band: cut at the plane itself.
            let t = sa / (sa - sb);
            if t.is_finite() {
                out.push(a + (b - a) * t.clamp(0.0, 1.0));
            }
        }
    }
    out
}

/// Keeps the part of `poly` inside the box `[lo, hi]`.
pub(crate) fn clip_to_box(mut poly: Vec<DVec3>, lo: DVec3, hi: DVec3, tol: f64) -> Vec<DVec3> {
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        poly = clip_keep(&poly, axis, axis.dot(lo), tol);
        poly = clip_keep(&poly, -axis, -axis.dot(hi), tol);
    }
    poly
}

/// A square in the plane `n . x = p` (unit `n`) centred on the projection of `centre`, with
/// half side `half`.
pub(crate) fn square_in_plane(n: DVec3, p: f64, centre: DVec3, half: f64) -> Vec<DVec3> {
    let c = centre - n * (n.dot(centre) - p);
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    vec![c + (u + v) * half, c + (v - u) * half, c - (u + v) * half, c + (u - v) * half]
}

/// The plane `n . x = p` cut to the box `[lo, hi]` (unordered clean-up is left to [`finish`]).
pub(crate) fn plane_in_box(n: DVec3, p: f64, lo: DVec3, hi: DVec3) -> Vec<DVec3> {
    let scale = box_scale(lo, hi);
    let half = (hi - lo).length().max(scale * 1e-9);
    let sq = square_in_plane(n, p, 0.5 * (lo + hi), half);
    clip_to_box(sq, lo, hi, 1e-12 * scale)
}

/// The vector area of a polygon (Newell's formula); its length is
/// the area and its direction the normal of counter-clockwise winding.
pub(crate) fn area_vector(poly: &[DVec3]) -> DVec3 {
    let k = poly.len();
    if k < 3 {
        return DVec3::ZERO;
    }
    let o = poly[0];
    let mut a = DVec3::ZERO;
    for i in 1..k - 1 {
        a += (poly[i] - o).cross(poly[i + 1] - o);
    }
    0.5 * a
}

/// Cleans a clipped polygon: merges vertices closer than `1e-12 * scale`, returns `None` when
/// nothing is left, a segment (the two points farthest apart) when the polygon is flat, and
/// otherwise the polygon wound counter-clockwise seen from the side `facing` points to.
pub(crate) fn finish(poly: Vec<DVec3>, facing: DVec3, scale: f64) -> Option<Vec<DVec3>> {
    let tol = 1e-12 * scale;
    let mut pts: Vec<DVec3> = Vec::with_capacity(poly.len());
    for q in poly {
        if pts.last().is_none_or(|&l: &DVec3| (l - q).length() > tol) {
            pts.push(q);
        }
    }
    while pts.len() > 1 && (pts[0] - pts[pts.len() - 1]).length() <= tol {
        pts.pop();
    }
    if pts.len() < 2 {
        return None;
    }
    let perimeter: f64 = (0..pts.len()).map(|i| (pts[(i + 1) % pts.len()] - pts[i]).length()).sum();
    let area = area_vector(&pts);
    if pts.len() == 2 || area.length() <= 1e-9 * perimeter * perimeter {
        let mut best = (0, 0, -1.0);
        for i in 0..pts.len() {
            for j in i + 1..pts.len() {
                let d = (pts[i] - pts[j]).length();
                if d > best.2 {
                    best = (i, j, d);
                }
            }
        }
        return (best.2 > tol).then(|| vec![pts[best.0], pts[best.1]]);
    }
    if area.dot(facing) < 0.0 {
        pts.reverse();
    }
    Some(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_a_square_by_a_diagonal_leaves_a_triangle() {
        let sq = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        let n = DVec3::new(-1.0, -1.0, 0.0).normalize();
        let tri = clip_keep(&sq, n, n.dot(DVec3::new(0.5, 0.5, 0.0)), 0.0);
        let tri = finish(tri, DVec3::Z, 1.0).unwrap();
        assert_eq!(tri.len(), 3);
        assert!((area_vector(&tri).z - 0.5).abs() < 1e-15);
        // Clipped away entirely.
        assert!(clip_keep(&sq, DVec3::X, 2.0, 0.0).is_empty());
    }

    #[test]
    fn finish_orients_and_degenerates() {
        let sq = vec![DVec3::ZERO, DVec3::Y, DVec3::new(1.0, 1.0, 0.0), DVec3::X];
        let p = finish(sq.clone(), DVec3::Z, 1.0).unwrap();
        assert!(area_vector(&p).z > 0.0);
        let p = finish(sq, DVec3::NEG_Z, 1.0).unwrap();
        assert!(area_vector(&p).z < 0.0);
        let line = vec![DVec3::ZERO, DVec3::X * 0.5, DVec3::X, DVec3::X * 0.25];
        assert_eq!(finish(line, DVec3::Z, 1.0).unwrap(), vec![DVec3::ZERO, DVec3::X]);
        assert!(finish(vec![DVec3::ONE, DVec3::ONE], DVec3::Z, 1.0).is_none());
    }
}

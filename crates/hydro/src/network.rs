//! The planar graph of the pore network and its faces.
//!
//! Nodes are particle centres, edges the bonded or touching pairs ("channels"). Each edge `e`
//! has two half-edges, `2e` from `i` to `j` and `2e + 1` back. Around every node the outgoing
//! half-edges are sorted by angle (the rotation system); the face to the left of a half-edge
//! `u -> v` continues with the half-edge leaving `v` that comes next clockwise after `v -> u`.
//! Walking these cycles gives every face once: bounded faces run counter-clockwise (positive
//! signed area) and are the fluid domains; the face of most negative area is the exterior of
//! the specimen; other non-positive faces (the outline of a cluster loose inside a pore, a tree
//! of pairs) are islands, sealed from the flow.

use hfdem_core::{cross, DVec2};

/// "No index" marker.
pub const NONE: u32 = u32::MAX;

/// What a face of the graph is to the fluid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceRole {
    /// A fluid domain, with its index.
    Domain(u32),
    /// The outside of the specimen (boundary conditions apply).
    Exterior,
    /// A sealed outline (loose cluster, tree of pairs).
    Island,
}

/// The key of the unordered pair `(i, j)`, `i < j`: `i << 32 | j`.
#[inline]
pub fn pair_key(i: u32, j: u32) -> u64 {
    let (a, b) = if i < j { (i, j) } else { (j, i) };
    ((a as u64) << 32) | b as u64
}

/// The two particles of a pair key.
#[inline]
pub fn key_pair(k: u64) -> (u32, u32) {
    ((k >> 32) as u32, k as u32)
}

/// The faces of the graph of one edge set, and the rotation system they were walked with.
#[derive(Debug, Clone, Default)]
pub struct Topology {
    /// Sorted edge keys (`pair_key`).
    pub edge_key: Vec<u64>,
    rot_start: Vec<u32>,
    rot_he: Vec<u32>,
    rot_angle: Vec<f64>,
    he_next: Vec<u32>,
    he_face: Vec<u32>,
    face_start: Vec<u32>,
    face_he: Vec<u32>,
    face_role: Vec<FaceRole>,
    /// Face of each domain.
    pub domain_face: Vec<u32>,
}

impl Topology {
    /// Builds the faces of the graph with edges `keys` (sorted, unique) on the node positions.
    pub fn build(position: &[DVec2], keys: &[u64]) -> Self {
        let n = position.len();
        let m = keys.len();
        let mut t = Topology {
            edge_key: keys.to_vec(),
            ..Default::default()
        };
        // rotation system
        let mut deg = vec![0u32; n + 1];
        for &k in keys {
            let (i, j) = key_pair(k);
            deg[i as usize] += 1;
            deg[j as usize] += 1;
        }
        t.rot_start = Vec::with_capacity(n + 1);
        let mut acc = 0u32;
        for d in deg.iter().take(n) {
            t.rot_start.push(acc);
            acc += d;
        }
        t.rot_start.push(acc);
        let mut fill: Vec<u32> = t.rot_start[..n].to_vec();
        t.rot_he = vec![0; 2 * m];
        t.rot_angle = vec![0.0; 2 * m];
        for (e, &k) in keys.iter().enumerate() {
            let (i, j) = key_pair(k);
            t.rot_he[fill[i as usize] as usize] = 2 * e as u32;
            fill[i as usize] += 1;
            t.rot_he[fill[j as usize] as usize] = 2 * e as u32 + 1;
            fill[j as usize] += 1;
        }
        let mut he_pos = vec![0u32; 2 * m];
        for v in 0..n {
            let (a, b) = (t.rot_start[v] as usize, t.rot_start[v + 1] as usize);
            let mut entries: Vec<(f64, u32, u32)> = t.rot_he[a..b]
                .iter()
                .map(|&h| {
                    let w = t.target(h);
                    let d = position[w as usize] - position[v];
                    (d.y.atan2(d.x), w, h)
                })
                .collect();
            entries.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            for (k, &(ang, _, h)) in entries.iter().enumerate() {
                t.rot_he[a + k] = h;
                t.rot_angle[a + k] = ang;
                he_pos[h as usize] = k as u32;
            }
        }
        // next half-edge of each face: clockwise after the twin around the target node
        t.he_next = vec![NONE; 2 * m];
        for h in 0..2 * m as u32 {
            let v = t.target(h) as usize;
            let twin = h ^ 1;
            let start = t.rot_start[v];
            let d = t.rot_start[v + 1] - start;
            let pos = he_pos[twin as usize];
            let prev = (pos + d - 1) % d;
            t.he_next[h as usize] = t.rot_he[(start + prev) as usize];
        }
        // faces
        t.he_face = vec![NONE; 2 * m];
        let mut areas = Vec::new();
        for h0 in 0..2 * m as u32 {
            if t.he_face[h0 as usize] != NONE {
                continue;
            }
            let f = t.face_start.len() as u32;
            t.face_start.push(t.face_he.len() as u32);
            let origin = position[t.origin(h0) as usize];
            let mut area2 = 0.0;
            let mut len2 = 0.0;
            let mut h = h0;
            loop {
                t.he_face[h as usize] = f;
                t.face_he.push(h);
                let a = position[t.origin(h) as usize] - origin;
                let b = position[t.target(h) as usize] - origin;
                area2 += cross(a, b);
                len2 += (b - a).length_squared();
                h = t.he_next[h as usize];
                if h == h0 {
                    break;
                }
            }
            // a face walked around a tree of pairs has zero area up to rounding: it is no
            // domain (a real pore has area2 / sum |e|^2 of order 0.1)
            let area2 = if area2.abs() <= 1e-9 * len2 {
                0.0
            } else {
                area2
            };
            areas.push(0.5 * area2);
        }
        t.face_start.push(t.face_he.len() as u32);
        // roles
        let mut exterior = NONE;
        let mut most_negative = 0.0;
        for (f, &a) in areas.iter().enumerate() {
            if a < most_negative {
                most_negative = a;
                exterior = f as u32;
            }
        }
        t.face_role = Vec::with_capacity(areas.len());
        for (f, &a) in areas.iter().enumerate() {
            if a > 0.0 {
                t.face_role
                    .push(FaceRole::Domain(t.domain_face.len() as u32));
                t.domain_face.push(f as u32);
            } else if f as u32 == exterior {
                t.face_role.push(FaceRole::Exterior);
            } else {
                t.face_role.push(FaceRole::Island);
            }
        }
        t
    }

    /// Number of edges.
    pub fn edge_count(&self) -> usize {
        self.edge_key.len()
    }

    /// Number of fluid domains.
    pub fn domain_count(&self) -> usize {
        self.domain_face.len()
    }

    /// Origin node of half-edge `h`.
    #[inline]
    pub fn origin(&self, h: u32) -> u32 {
        let (i, j) = key_pair(self.edge_key[(h >> 1) as usize]);
        if h & 1 == 0 {
            i
        } else {
            j
        }
    }

    /// Target node of half-edge `h`.
    #[inline]
    pub fn target(&self, h: u32) -> u32 {
        self.origin(h ^ 1)
    }

    /// The next half-edge around the face of `h`.
    #[inline]
    pub fn next(&self, h: u32) -> u32 {
        self.he_next[h as usize]
    }

    /// The role of the face to the left of half-edge `h`.
    #[inline]
    pub fn role_of(&self, h: u32) -> FaceRole {
        self.face_role[self.he_face[h as usize] as usize]
    }

    /// The half-edges around domain `d`, in order (counter-clockwise).
    #[inline]
    pub fn domain_half_edges(&self, d: u32) -> &[u32] {
        let f = self.domain_face[d as usize] as usize;
        &self.face_he[self.face_start[f] as usize..self.face_start[f + 1] as usize]
    }

    /// The mean of the centres around domain `d` (its centroid for a triangle), m.
    pub fn domain_centroid(&self, position: &[DVec2], d: u32) -> DVec2 {
        let hs = self.domain_half_edges(d);
        hs.iter()
            .map(|&h| position[self.origin(h) as usize])
            .sum::<DVec2>()
            / hs.len() as f64
    }

    /// The half-edge `i -> j` of this topology, if the pair is an edge.
    pub fn find_half_edge(&self, i: u32, j: u32) -> Option<u32> {
        let e = self.edge_key.binary_search(&pair_key(i, j)).ok()? as u32;
        Some(if i < j { 2 * e } else { 2 * e + 1 })
    }

    /// The face role of the angular sector around node `u` that contains direction `angle`
    /// (radians, atan2 convention), as walked at build time: the face to the left of the
    /// outgoing half-edge that precedes the direction counter-clockwise. `None` for a node
    /// without edges.
    pub fn role_at_corner(&self, u: u32, angle: f64) -> Option<FaceRole> {
        let (a, b) = (
            self.rot_start[u as usize] as usize,
            self.rot_start[u as usize + 1] as usize,
        );
        if a == b {
            return None;
        }
        let angles = &self.rot_angle[a..b];
        // entries with angle <= `angle`
        let k = angles.partition_point(|&x| x <= angle);
        let pos = if k == 0 { b - a - 1 } else { k - 1 };
        Some(self.role_of(self.rot_he[a + pos]))
    }

    /// The domains with a corner at node `v` (each once per corner).
    pub fn domains_at(&self, v: u32) -> impl Iterator<Item = u32> + '_ {
        let (a, b) = (
            self.rot_start[v as usize] as usize,
            self.rot_start[v as usize + 1] as usize,
        );
        self.rot_he[a..b]
            .iter()
            .filter_map(|&h| match self.role_of(h) {
                FaceRole::Domain(d) => Some(d),
                _ => None,
            })
    }

    /// Number of edges at node `v`.
    pub fn degree(&self, v: u32) -> u32 {
        self.rot_start[v as usize + 1] - self.rot_start[v as usize]
    }

    /// Whether the polygon of domain `d` (its node centres) contains `point`, and its area, m^2.
    pub fn domain_polygon_contains(&self, position: &[DVec2], d: u32, point: DVec2) -> (bool, f64) {
        let mut inside = false;
        let mut area2 = 0.0;
        for &h in self.domain_half_edges(d) {
            let a = position[self.origin(h) as usize];
            let b = position[self.target(h) as usize];
            area2 += cross(a - point, b - point);
            if (a.y > point.y) != (b.y > point.y) {
                let x = a.x + (point.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > point.x {
                    inside = !inside;
                }
            }
        }
        (inside, 0.5 * area2)
    }

    /// The half-edges on the exterior face.
    pub fn exterior_half_edges(&self) -> impl Iterator<Item = u32> + '_ {
        (0..self.he_face.len() as u32).filter(|&h| self.role_of(h) == FaceRole::Exterior)
    }

    /// The domain whose polygon (of node centres) contains `point`, the largest if several do
    /// (non-planar corner cases).
    pub fn domain_containing(&self, position: &[DVec2], point: DVec2) -> Option<u32> {
        let mut best: Option<(u32, f64)> = None;
        for d in 0..self.domain_count() as u32 {
            let (inside, area) = self.domain_polygon_contains(position, d, point);
            if inside && best.is_none_or(|(_, ar)| area > ar) {
                best = Some((d, area));
            }
        }
        best.map(|b| b.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_with_diagonal() -> (Vec<DVec2>, Vec<u64>) {
        let p = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ];
        let mut k = vec![
            pair_key(0, 1),
            pair_key(1, 2),
            pair_key(2, 3),
            pair_key(3, 0),
            pair_key(0, 2),
        ];
        k.sort_unstable();
        (p, k)
    }

    #[test]
    fn a_square_with_a_diagonal_has_two_triangles_and_an_exterior() {
        let (p, k) = square_with_diagonal();
        let t = Topology::build(&p, &k);
        assert_eq!(t.domain_count(), 2);
        let ext = t
            .face_role
            .iter()
            .filter(|r| **r == FaceRole::Exterior)
            .count();
        assert_eq!(ext, 1);
        for d in 0..2 {
            assert_eq!(t.domain_half_edges(d).len(), 3);
        }
        // the point (0.7, 0.3) lies in the triangle 0-1-2
        let d = t.domain_containing(&p, DVec2::new(0.7, 0.3)).unwrap();
        let nodes: Vec<u32> = t
            .domain_half_edges(d)
            .iter()
            .map(|&h| t.origin(h))
            .collect();
        assert!(nodes.contains(&1) && !nodes.contains(&3));
        // the exterior sector at node 0 (pointing to -x, -y)
        assert_eq!(
            t.role_at_corner(0, (-1.0f64).atan2(-1.0)),
            Some(FaceRole::Exterior)
        );
    }

    #[test]
    fn a_dangling_edge_stays_inside_its_face() {
        let (mut p, mut k) = square_with_diagonal();
        k.retain(|&x| x != pair_key(0, 2));
        p.push(DVec2::new(0.5, 0.5));
        k.push(pair_key(0, 4));
        k.sort_unstable();
        let t = Topology::build(&p, &k);
        assert_eq!(t.domain_count(), 1);
        assert_eq!(t.domain_half_edges(0).len(), 6);
    }
}

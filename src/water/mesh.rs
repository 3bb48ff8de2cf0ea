//! Closed triangle meshes for solids: validation, an AABB BVH, exact signed distance
//! (angle-weighted pseudo-normals) and a winding-number inside test.

use nalgebra::Vector3;

use crate::error::{Error, Result};

type V3 = Vector3<f32>;
type D3 = Vector3<f64>;

/// Maximum triangles per BVH leaf.
const LEAF_SIZE: usize = 4;
/// Traversal stack size; median splits keep the depth below 33, so this cannot overflow.
const STACK_SIZE: usize = 64;
/// Largest supported triangle count (keeps edge slots clear of the markers below).
const MAX_TRIANGLES: usize = 1 << 30;
/// Largest |coordinate| of a mesh vertex (m).
const MAX_COORDINATE: f32 = 1e30;
/// Edge-slot marker: the edge has one triangle.
const OPEN: u32 = u32::MAX;
/// Edge-slot marker: the edge has three or more triangles.
const MULTI: u32 = u32::MAX - 1;

/// Result of [`TriMesh::closest`].
#[derive(Clone, Copy, Debug)]
pub struct MeshQuery {
    /// Closest point on the surface.
    pub closest: Vector3<f32>,
    /// Signed distance: negative inside, positive outside.
    pub distance: f32,
    /// Unit outward direction to push a point out along.
    pub normal: Vector3<f32>,
}

/// A closed, consistently oriented triangle mesh in its local frame, with a BVH for exact queries.
#[derive(Clone)]
pub struct TriMesh {
    /// Triangles in BVH order, wound counter-clockwise seen from outside.
    tris: Vec<Tri>,
    /// Sign data per triangle, in BVH order.
    info: Vec<TriInfo>,
    /// Angle-weighted pseudo-normal per vertex (zero for unused vertices).
    vertex_normals: Vec<V3>,
    nodes: Vec<Node>,
    lo: V3,
    hi: V3,
    /// Below this distance a point counts as on the surface and gets the pseudo-normal.
    surface_eps: f32,
    /// Whether the input was inward-facing and got flipped.
    #[cfg_attr(not(test), allow(dead_code))]
    flipped: bool,
    /// The input as given (checkpoints rebuild the mesh from it).
    source: (Vec<V3>, Vec<u32>),
}

/// Hot query data of one triangle.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v: [V3; 3],
    /// Unit face normal (outward).
    n: V3,
}

/// Cold sign data of one triangle.
#[derive(Clone, Copy, Debug)]
struct TriInfo {
    verts: [u32; 3],
    /// Pseudo-normal of edge k (corner k to corner k+1).
    edges: [V3; 3],
}

/// BVH node: a leaf when `count > 0` (triangles `start..start+count`), otherwise children
/// `start` and `start + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    start: u32,
    count: u32,
}

/// Closest feature of a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Feature {
    Vertex(u8),
    /// Edge k runs from corner k to corner (k + 1) % 3.
    Edge(u8),
    Face,
}

fn d3(v: &V3) -> D3 {
    v.cast::<f64>()
}

fn f3(v: &D3) -> V3 {
    v.cast::<f32>()
}

fn unit_or_zero(v: D3) -> D3 {
    let n = v.norm();
    if n > 1e-12 {
        v / n
    } else {
        D3::zeros()
    }
}

impl TriMesh {
    /// Validates and builds. positions: vertex positions; indices: 3 per triangle.
    ///
    /// Inward-facing meshes (negative volume) are flipped to face outward.
    pub fn new(positions: &[Vector3<f32>], indices: &[u32]) -> Result<TriMesh> {
        let tri_idx = validate_basic(positions, indices)?;
        let n_tri = tri_idx.len();

        // Bounds of the vertices the triangles use.
        let mut lo = V3::repeat(f32::INFINITY);
        let mut hi = V3::repeat(f32::NEG_INFINITY);
        for t in &tri_idx {
            for &v in t {
                lo = lo.inf(&positions[v as usize]);
                hi = hi.sup(&positions[v as usize]);
            }
        }
        let diag = (d3(&hi) - d3(&lo)).norm();
        check_degenerate(positions, &tri_idx, diag)?;

        let adj = check_edges(&tri_idx, positions.len())?;
        check_vertex_fans(&tri_idx, &adj, positions.len())?;

        // Signed volume about the bounds centre, with a scale for "about zero".
        let centre = (d3(&lo) + d3(&hi)) * 0.5;
        let (mut volume, mut scale) = (0.0f64, 0.0f64);
        for t in &tri_idx {
            let [a, b, c] = t.map(|v| d3(&positions[v as usize]) - centre);
            let v = a.dot(&b.cross(&c)) / 6.0;
            volume += v;
            scale += v.abs();
        }
        if volume.abs() <= 1e-9 * scale {
            return Err(Error::invalid(format!(
                "mesh encloses no volume (signed volume {volume:e}): it is flat, or its shells \
                 cancel out; solids must be closed meshes that enclose a volume"
            )));
        }
        let flipped = volume < 0.0;
        let mut tri_idx = tri_idx;
        // Slot of the other triangle across local edge j, in the final winding.
        let other_tri = |t: usize, j: usize| -> usize {
            let old_j = if flipped { 2 - j } else { j };
            adj[t * 3 + old_j] as usize / 3
        };
        if flipped {
            for t in &mut tri_idx {
                t.swap(1, 2);
            }
        }

        // Pseudo-normals (Baerentzen & Aanaes 2005), in f64.
        let faces: Vec<D3> = tri_idx
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| d3(&positions[v as usize]));
                // Non-zero: degenerate triangles were rejected.
                (b - a).cross(&(c - a)).normalize()
            })
            .collect();
        let mut vsum = vec![D3::zeros(); positions.len()];
        for (t, idx) in tri_idx.iter().enumerate() {
            let p = idx.map(|v| d3(&positions[v as usize]));
            for k in 0..3 {
                let u = p[(k + 1) % 3] - p[k];
                let w = p[(k + 2) % 3] - p[k];
                let angle = u.cross(&w).norm().atan2(u.dot(&w));
                vsum[idx[k] as usize] += faces[t] * angle;
            }
        }
        let vertex_normals: Vec<V3> = vsum.into_iter().map(|n| f3(&unit_or_zero(n))).collect();

        // BVH over triangle box centres: median split on the longest axis.
        let corners: Vec<[V3; 3]> = tri_idx
            .iter()
            .map(|t| t.map(|v| positions[v as usize]))
            .collect();
        let (nodes, order) = build_bvh(&corners);

        let mut tris = Vec::with_capacity(n_tri);
        let mut info = Vec::with_capacity(n_tri);
        for &t in &order {
            let t = t as usize;
            tris.push(Tri {
                v: corners[t],
                n: f3(&faces[t]),
            });
            let edges = [0, 1, 2].map(|j| f3(&unit_or_zero(faces[t] + faces[other_tri(t, j)])));
            info.push(TriInfo {
                verts: tri_idx[t],
                edges,
            });
        }

        let extent = lo.abs().sup(&hi.abs()).max();
        let surface_eps = 1e-6 * (diag as f32).max(extent);

        Ok(TriMesh {
            tris,
            info,
            vertex_normals,
            nodes,
            lo,
            hi,
            surface_eps,
            flipped,
            source: (positions.to_vec(), indices.to_vec()),
        })
    }

    /// The vertex positions and indices it was built from.
    pub fn source(&self) -> (&[V3], &[u32]) {
        (&self.source.0, &self.source.1)
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Axis-aligned bounds (min, max) of the vertices used by the triangles.
    pub fn bounds(&self) -> (Vector3<f32>, Vector3<f32>) {
        (self.lo, self.hi)
    }

    /// Exact signed distance to the surface: negative inside, positive outside.
    pub fn signed_distance(&self, p: &Vector3<f32>) -> f32 {
        self.closest(p).distance
    }

    /// Closest surface point, signed distance, and unit outward direction to push a point out along:
    /// for a point off the surface, (p - closest)/|p - closest| flipped to point outward when inside;
    /// on the surface, the angle-weighted pseudo-normal. `p - distance * normal == closest`.
    /// A non-finite `p` gives NaN fields.
    pub fn closest(&self, p: &Vector3<f32>) -> MeshQuery {
        if !p.iter().all(|c| c.is_finite()) {
            let nan = V3::repeat(f32::NAN);
            return MeshQuery {
                closest: nan,
                distance: f32::NAN,
                normal: nan,
            };
        }
        let (t, feature, q) = self.nearest(p);
        let info = &self.info[t];
        let face = self.tris[t].n;
        let pseudo = match feature {
            Feature::Face => face,
            Feature::Edge(k) => info.edges[k as usize],
            Feature::Vertex(k) => self.vertex_normals[info.verts[k as usize] as usize],
        };
        let diff = p - q;
        let d = diff.norm();
        let inside = diff.dot(&pseudo) < 0.0;
        let normal = if d > self.surface_eps {
            if inside {
                -diff / d
            } else {
                diff / d
            }
        } else if pseudo != V3::zeros() {
            pseudo
        } else {
            face
        };
        MeshQuery {
            closest: q,
            distance: if inside { -d } else { d },
            normal,
        }
    }

    /// Robust inside test (generalised winding number > 0.5), independent of the distance code, for tests.
    /// Brute force over all triangles.
    pub fn contains(&self, p: &Vector3<f32>) -> bool {
        let p = d3(p);
        let mut omega = 0.0f64;
        for t in &self.tris {
            let [a, b, c] = t.v.map(|v| d3(&v) - p);
            let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
            let num = a.dot(&b.cross(&c));
            let den = la * lb * lc + a.dot(&b) * lc + a.dot(&c) * lb + b.dot(&c) * la;
            omega += 2.0 * num.atan2(den);
        }
        omega / (4.0 * std::f64::consts::PI) > 0.5
    }

    /// Closest triangle (BVH order), its feature, and the closest point.
    fn nearest(&self, p: &V3) -> (usize, Feature, V3) {
        let mut best_d2 = f32::INFINITY;
        let mut best = (0usize, Feature::Vertex(0), self.tris[0].v[0]);
        let mut stack = [(0u32, 0.0f32); STACK_SIZE];
        stack[0] = (0, box_dist2(&self.nodes[0], p));
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let (ni, nd2) = stack[sp];
            if nd2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[ni as usize];
            if node.count > 0 {
                let start = node.start as usize;
                for t in start..start + node.count as usize {
                    let tri = &self.tris[t];
                    let [a, b, c] = &tri.v;
                    // The plane distance bounds the triangle distance from below.
                    let h = tri.n.dot(&(p - a));
                    if h * h >= best_d2 {
                        continue;
                    }
                    let (q, f) = closest_on_triangle(p, a, b, c);
                    let d2 = (p - q).norm_squared();
                    if d2 < best_d2 {
                        best_d2 = d2;
                        best = (t, f, q);
                    }
                }
            } else {
                let l = node.start;
                let dl = box_dist2(&self.nodes[l as usize], p);
                let dr = box_dist2(&self.nodes[l as usize + 1], p);
                let ((near, dn), (far, df)) = if dl <= dr {
                    ((l, dl), (l + 1, dr))
                } else {
                    ((l + 1, dr), (l, dl))
                };
                if df < best_d2 {
                    stack[sp] = (far, df);
                    sp += 1;
                }
                if dn < best_d2 {
                    stack[sp] = (near, dn);
                    sp += 1;
                }
            }
        }
        best
    }
}

/// Non-empty, multiple of 3, finite positions, indices in range, no repeated index.
fn validate_basic(positions: &[V3], indices: &[u32]) -> Result<Vec<[u32; 3]>> {
    if positions.is_empty() || indices.is_empty() {
        return Err(Error::invalid(format!(
            "mesh is empty ({} positions, {} indices); a closed solid needs at least 4 \
             vertices and 4 triangles (3 indices per triangle)",
            positions.len(),
            indices.len()
        )));
    }
    if indices.len() % 3 != 0 {
        return Err(Error::invalid(format!(
            "mesh index count {} is not a multiple of 3; pass exactly 3 vertex indices per triangle",
            indices.len()
        )));
    }
    if positions.len() > u32::MAX as usize || indices.len() / 3 > MAX_TRIANGLES {
        return Err(Error::invalid(format!(
            "mesh is too large ({} positions, {} triangles); at most {MAX_TRIANGLES} triangles \
             and 2^32 vertices are supported; split it into several solids",
            positions.len(),
            indices.len() / 3
        )));
    }
    for (i, p) in positions.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(Error::invalid(format!(
                "mesh vertex {i} has a non-finite position [{}, {}, {}]; all positions must be finite",
                p.x, p.y, p.z
            )));
        }
        // Beyond this the bounding box's extent (and the distance cache sized from it) overflows
        // f32 (a panic found by tests/fuzz_capi.rs: vertices at +-f32::MAX).
        if p.iter().any(|c| c.abs() > MAX_COORDINATE) {
            return Err(Error::invalid(format!(
                "mesh vertex {i} at [{}, {}, {}] is more than {MAX_COORDINATE:e} m from the origin; \
                 give the mesh in metres, near the simulated domain",
                p.x, p.y, p.z
            )));
        }
    }
    let mut tris = Vec::with_capacity(indices.len() / 3);
    for (t, c) in indices.chunks_exact(3).enumerate() {
        let idx = [c[0], c[1], c[2]];
        if let Some(&v) = idx.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(Error::invalid(format!(
                "mesh triangle {t} ({}, {}, {}) refers to vertex {v}, which is out of range: only \
                 {} positions were given (valid indices are 0..{})",
                idx[0],
                idx[1],
                idx[2],
                positions.len(),
                positions.len()
            )));
        }
        if idx[0] == idx[1] || idx[1] == idx[2] || idx[0] == idx[2] {
            return Err(Error::invalid(format!(
                "mesh triangle {t} ({}, {}, {}) is degenerate: it uses a vertex index twice; \
                 remove it",
                idx[0], idx[1], idx[2]
            )));
        }
        tris.push(idx);
    }
    Ok(tris)
}

/// Rejects triangles whose area is below 1e-12 of the squared bounding-box diagonal.
fn check_degenerate(positions: &[V3], tris: &[[u32; 3]], diag: f64) -> Result<()> {
    let min_area = 1e-12 * diag * diag;
    for (t, idx) in tris.iter().enumerate() {
        let [a, b, c] = idx.map(|v| d3(&positions[v as usize]));
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        if area <= min_area {
            return Err(Error::invalid(format!(
                "mesh triangle {t} ({}, {}, {}) is degenerate: its area {area:e} is below \
                 {min_area:e} (1e-12 x squared bounding-box diagonal); remove zero-area \
                 triangles (e.g. with coincident or collinear vertices) before passing the mesh",
                idx[0], idx[1], idx[2]
            )));
        }
    }
    Ok(())
}

/// Checks every edge is used by exactly two triangles in opposite directions.
/// Returns, per edge slot `t * 3 + j` (corner j to corner j+1), the other triangle's slot.
fn check_edges(tris: &[[u32; 3]], n_vertices: usize) -> Result<Vec<u32>> {
    let n_slots = tris.len() * 3;
    let edge = |slot: usize| {
        let (t, j) = (slot / 3, slot % 3);
        (tris[t][j], tris[t][(j + 1) % 3])
    };
    // Bucket edge slots by their smaller vertex (counting sort), then match within buckets.
    let mut start = vec![0u32; n_vertices + 1];
    for slot in 0..n_slots {
        let (a, b) = edge(slot);
        start[a.min(b) as usize + 1] += 1;
    }
    for v in 0..n_vertices {
        start[v + 1] += start[v];
    }
    let mut fill = start.clone();
    let mut entries = vec![(0u32, 0u32); n_slots];
    for slot in 0..n_slots {
        let (a, b) = edge(slot);
        let lo = a.min(b) as usize;
        entries[fill[lo] as usize] = (a.max(b), slot as u32);
        fill[lo] += 1;
    }
    drop(fill);
    let mut adj = vec![OPEN; n_slots];
    for v in 0..n_vertices {
        let bucket = &mut entries[start[v] as usize..start[v + 1] as usize];
        bucket.sort_unstable();
        for group in bucket.chunk_by(|x, y| x.0 == y.0) {
            match group {
                [_] => {}
                [(_, s0), (_, s1)] => {
                    adj[*s0 as usize] = *s1;
                    adj[*s1 as usize] = *s0;
                }
                _ => group.iter().for_each(|&(_, s)| adj[s as usize] = MULTI),
            }
        }
    }
    // Report the first problem in triangle order.
    for (slot, &partner) in adj.iter().enumerate() {
        let t = slot / 3;
        let (a, b) = edge(slot);
        let (lo, hi) = (a.min(b), a.max(b));
        match partner {
            OPEN => {
                return Err(Error::invalid(format!(
                    "mesh is not closed (open mesh): edge ({lo}, {hi}) is used by 1 triangle(s) \
                     (triangle {t}); solids must be closed, watertight meshes; fill the hole, or \
                     weld duplicate vertices if the mesh was exported with split vertices (e.g. STL)"
                )));
            }
            MULTI => {
                let bucket = &entries[start[lo as usize] as usize..start[lo as usize + 1] as usize];
                let users: Vec<String> = bucket
                    .iter()
                    .filter(|e| e.0 == hi)
                    .map(|e| (e.1 / 3).to_string())
                    .collect();
                return Err(Error::invalid(format!(
                    "mesh is not manifold: edge ({lo}, {hi}) is used by {} triangles ({}); every \
                     edge of a closed solid must belong to exactly two triangles; remove \
                     duplicate triangles or split touching solids into separate meshes",
                    users.len(),
                    users.join(", ")
                )));
            }
            other => {
                let (ot, oj) = (other as usize / 3, other as usize % 3);
                // Opposite direction means the other triangle runs b -> a.
                if tris[ot][oj] != b {
                    return Err(Error::invalid(format!(
                        "mesh is inconsistently oriented: triangles {} and {} both run along \
                         edge ({a} -> {b}) in the same direction; all triangles must wind the \
                         same way (counter-clockwise seen from outside); flip one of them",
                        t.min(ot),
                        t.max(ot)
                    )));
                }
            }
        }
    }
    Ok(adj)
}

/// Checks the triangles around each vertex form a single fan (no pinched vertices).
fn check_vertex_fans(tris: &[[u32; 3]], adj: &[u32], n_vertices: usize) -> Result<()> {
    let n_slots = tris.len() * 3;
    let mut seen_vertex = vec![false; n_vertices];
    let mut visited = vec![false; n_slots];
    for start in 0..n_slots {
        if visited[start] {
            continue;
        }
        let v = tris[start / 3][start % 3] as usize;
        if seen_vertex[v] {
            return Err(Error::invalid(format!(
                "mesh is not manifold at vertex {v}: its triangles form more than one fan (e.g. \
                 two solids touching at a single point); give each solid its own copy of the \
                 vertex, or split them into separate meshes"
            )));
        }
        seen_vertex[v] = true;
        // Walk around v: leave corner k of t across edge k (v -> next); the neighbour runs
        // next -> v along its edge j', so v is its corner j' + 1.
        let mut s = start;
        for _ in 0..n_slots {
            visited[s] = true;
            let o = adj[s] as usize;
            s = (o / 3) * 3 + (o % 3 + 1) % 3;
            if s == start {
                break;
            }
        }
    }
    Ok(())
}

/// Builds the BVH over triangle corners; returns nodes and the triangle order of the leaves.
fn build_bvh(corners: &[[V3; 3]]) -> (Vec<Node>, Vec<u32>) {
    let n = corners.len();
    // Twice the box centre of each triangle, with its index.
    let mut items: Vec<([f32; 3], u32)> = corners
        .iter()
        .enumerate()
        .map(|(t, [a, b, c])| {
            let m = a.inf(b).inf(c) + a.sup(b).sup(c);
            ([m.x, m.y, m.z], t as u32)
        })
        .collect();
    let blank = Node {
        lo: [f32::INFINITY; 3],
        hi: [f32::NEG_INFINITY; 3],
        start: 0,
        count: 0,
    };
    let mut nodes = Vec::with_capacity(2 * n.div_ceil(LEAF_SIZE) + 1);
    nodes.push(blank);
    let mut work = vec![(0usize, 0usize, n)];
    while let Some((ni, start, end)) = work.pop() {
        if end - start <= LEAF_SIZE {
            nodes[ni].start = start as u32;
            nodes[ni].count = (end - start) as u32;
            continue;
        }
        let mut clo = [f32::INFINITY; 3];
        let mut chi = [f32::NEG_INFINITY; 3];
        for (c, _) in &items[start..end] {
            for k in 0..3 {
                clo[k] = clo[k].min(c[k]);
                chi[k] = chi[k].max(c[k]);
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
            .unwrap_or(0);
        let mid = (start + end) / 2;
        items[start..end]
            .select_nth_unstable_by(mid - start, |x, y| x.0[axis].total_cmp(&y.0[axis]));
        let left = nodes.len();
        nodes.push(blank);
        nodes.push(blank);
        nodes[ni].start = left as u32;
        work.push((left, start, mid));
        work.push((left + 1, mid, end));
    }
    let order: Vec<u32> = items.into_iter().map(|(_, t)| t).collect();
    // Boxes bottom-up: children always come after their parent.
    for ni in (0..nodes.len()).rev() {
        let node = nodes[ni];
        let (mut lo, mut hi) = (node.lo, node.hi);
        if node.count > 0 {
            let range = node.start as usize..(node.start + node.count) as usize;
            for &t in &order[range] {
                for v in &corners[t as usize] {
                    for k in 0..3 {
                        lo[k] = lo[k].min(v[k]);
                        hi[k] = hi[k].max(v[k]);
                    }
                }
            }
        } else {
            for child in &nodes[node.start as usize..node.start as usize + 2] {
                for k in 0..3 {
                    lo[k] = lo[k].min(child.lo[k]);
                    hi[k] = hi[k].max(child.hi[k]);
                }
            }
        }
        nodes[ni].lo = lo;
        nodes[ni].hi = hi;
    }
    (nodes, order)
}

/// Squared distance from `p` to the node's box (0 inside).
#[inline]
fn box_dist2(n: &Node, p: &V3) -> f32 {
    let mut d2 = 0.0;
    for k in 0..3 {
        let a = n.lo[k] - p[k];
        let b = p[k] - n.hi[k];
        let d = if a > b { a } else { b };
        let d = if d > 0.0 { d } else { 0.0 };
        d2 += d * d;
    }
    d2
}

/// Closest point on triangle abc to p and its feature (Ericson, Real-Time Collision Detection 5.1.5).
#[inline]
fn closest_on_triangle(p: &V3, a: &V3, b: &V3, c: &V3) -> (V3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (*a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (*b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (*c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w, Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::ErrorKind;
    use std::collections::HashMap;

    fn v(x: f32, y: f32, z: f32) -> V3 {
        V3::new(x, y, z)
    }

    /// Small deterministic RNG (xorshift64*).
    struct Rng(u64);
    impl Rng {
        fn next_f32(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (x >> 40) as f32 / (1u64 << 24) as f32
        }
        fn in_box(&mut self, lo: f32, hi: f32) -> V3 {
            let mut c = || lo + (hi - lo) * self.next_f32();
            v(c(), c(), c())
        }
    }

    /// Unit cube [0, 1]^3, vertex index x + 2y + 4z, outward winding.
    fn cube() -> (Vec<V3>, Vec<u32>) {
        let mut p = Vec::new();
        for i in 0..8 {
            p.push(v(
                (i & 1) as f32,
                ((i >> 1) & 1) as f32,
                ((i >> 2) & 1) as f32,
            ));
        }
        #[rustfmt::skip]
        let idx = vec![
            0, 2, 3, 0, 3, 1, // z = 0
            4, 5, 7, 4, 7, 6, // z = 1
            0, 1, 5, 0, 5, 4, // y = 0
            2, 6, 7, 2, 7, 3, // y = 1
            0, 4, 6, 0, 6, 2, // x = 0
            1, 3, 7, 1, 7, 5, // x = 1
        ];
        (p, idx)
    }

    fn cube_sdf(p: &V3) -> f32 {
        let q = (p - V3::repeat(0.5)).abs() - V3::repeat(0.5);
        q.sup(&V3::zeros()).norm() + q.max().min(0.0)
    }

    fn icosphere(level: u32, r: f64) -> (Vec<V3>, Vec<u32>) {
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut p: Vec<D3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| D3::new(x, y, z).normalize())
        .collect();
        #[rustfmt::skip]
        let mut f: Vec<[u32; 3]> = vec![
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ];
        for _ in 0..level {
            let mut mids: HashMap<(u32, u32), u32> = HashMap::new();
            let mut mid = |a: u32, b: u32, p: &mut Vec<D3>| {
                *mids.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    p.push(((p[a as usize] + p[b as usize]) * 0.5).normalize());
                    (p.len() - 1) as u32
                })
            };
            let mut g = Vec::with_capacity(f.len() * 4);
            for [a, b, c] in f {
                let ab = mid(a, b, &mut p);
                let bc = mid(b, c, &mut p);
                let ca = mid(c, a, &mut p);
                g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            f = g;
        }
        let pos = p.iter().map(|q| f3(&(q * r))).collect();
        (pos, f.into_iter().flatten().collect())
    }

    /// Boundary of a union of unit voxels, with outward quads split into triangles.
    /// The cells must not touch only along an edge or at a corner.
    fn voxels(cells: &[[i32; 3]]) -> (Vec<V3>, Vec<u32>) {
        let n = 4; // lattice vertices per axis; cells lie in 0..3
        let id = |x: i32, y: i32, z: i32| (x + n * (y + n * z)) as u32;
        let mut p = Vec::new();
        for z in 0..n {
            for y in 0..n {
                for x in 0..n {
                    p.push(v(x as f32, y as f32, z as f32));
                }
            }
        }
        let mut idx = Vec::new();
        for c in cells {
            for axis in 0..3 {
                for side in [0, 1] {
                    let mut nb = *c;
                    nb[axis] += if side == 1 { 1 } else { -1 };
                    if cells.contains(&nb) {
                        continue;
                    }
                    let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                    let corner = |du: i32, dw: i32| {
                        let mut q = *c;
                        q[axis] += side;
                        q[u] += du;
                        q[w] += dw;
                        id(q[0], q[1], q[2])
                    };
                    let (a, b, cc, d) = (corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1));
                    // (u, w, axis) is right-handed, so a-b-c-d is counter-clockwise seen from +axis.
                    if side == 1 {
                        idx.extend([a, b, cc, a, cc, d]);
                    } else {
                        idx.extend([a, cc, b, a, d, cc]);
                    }
                }
            }
        }
        (p, idx)
    }

    /// A 2x2x2 block with one corner cell removed: sharp concave edges and a concave corner.
    fn notched_block() -> (Vec<V3>, Vec<u32>) {
        let mut cells = Vec::new();
        for z in 0..2 {
            for y in 0..2 {
                for x in 0..2 {
                    if [x, y, z] != [1, 1, 1] {
                        cells.push([x, y, z]);
                    }
                }
            }
        }
        voxels(&cells)
    }

    fn torus(big: f64, small: f64, nu: u32, nv: u32) -> (Vec<V3>, Vec<u32>) {
        let mut p = Vec::new();
        for i in 0..nu {
            let u = 2.0 * std::f64::consts::PI * i as f64 / nu as f64;
            for j in 0..nv {
                let w = 2.0 * std::f64::consts::PI * j as f64 / nv as f64;
                let rho = big + small * w.cos();
                p.push(f3(&D3::new(rho * u.cos(), rho * u.sin(), small * w.sin())));
            }
        }
        let id = |i: u32, j: u32| (i % nu) * nv + (j % nv);
        let mut idx = Vec::new();
        for i in 0..nu {
            for j in 0..nv {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                idx.extend([a, b, c, a, c, d]);
            }
        }
        (p, idx)
    }

    /// Reference point-triangle distance, independent of Ericson's routine: plane projection
    /// when it falls inside, otherwise the nearest of the three edges (f64).
    fn ref_tri_dist(p: &D3, a: &D3, b: &D3, c: &D3) -> f64 {
        let n = (b - a).cross(&(c - a)).normalize();
        let h = (p - a).dot(&n);
        let q = p - n * h;
        let inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|(x, y)| (*y - *x).cross(&(q - *x)).dot(&n) >= 0.0);
        if inside {
            return h.abs();
        }
        [(a, b), (b, c), (c, a)]
            .iter()
            .map(|(x, y)| {
                let e = *y - *x;
                let s = ((p - *x).dot(&e) / e.norm_squared()).clamp(0.0, 1.0);
                (p - (*x + e * s)).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn err_msg(r: Result<TriMesh>) -> String {
        match r {
            Ok(_) => panic!("mesh should be rejected"),
            Err(e) => {
                assert_eq!(e.kind, ErrorKind::InvalidArgument);
                e.message
            }
        }
    }

    fn close(a: &V3, b: &V3, tol: f32) -> bool {
        (a - b).norm() <= tol
    }

    #[test]
    fn is_send_sync() {
        fn check<T: Send + Sync>() {}
        check::<TriMesh>();
        check::<MeshQuery>();
    }

    #[test]
    fn cube_basics() {
        let (p, i) = cube();
        let m = TriMesh::new(&p, &i).unwrap();
        assert_eq!(m.triangle_count(), 12);
        assert!(!m.flipped, "the outward cube must not be flipped");
        let (lo, hi) = m.bounds();
        assert_eq!(lo, V3::zeros());
        assert_eq!(hi, V3::repeat(1.0));
    }

    #[test]
    fn cube_analytic_points() {
        let (p, i) = cube();
        cube_points(&TriMesh::new(&p, &i).unwrap());
    }

    /// Checks the cube against hand-computed values; also used for the flipped cube.
    fn cube_points(m: &TriMesh) {
        let s3 = 3f32.sqrt();
        let s2 = 2f32.sqrt();
        // (point, signed distance, closest point, normal); tolerance 1e-6 (f32 rounding).
        let cases = [
            // Inside: centre (the normal there is one of the six face normals; checked below).
            (v(0.5, 0.5, 0.1), -0.1, v(0.5, 0.5, 0.0), v(0.0, 0.0, -1.0)),
            (v(0.9, 0.5, 0.5), -0.1, v(1.0, 0.5, 0.5), v(1.0, 0.0, 0.0)),
            (
                v(0.2, 0.3, 0.25),
                -0.2,
                v(0.0, 0.3, 0.25),
                v(-1.0, 0.0, 0.0),
            ),
            // Outside a face.
            (v(0.5, 0.5, 1.25), 0.25, v(0.5, 0.5, 1.0), v(0.0, 0.0, 1.0)),
            (v(0.3, -2.0, 0.7), 2.0, v(0.3, 0.0, 0.7), v(0.0, -1.0, 0.0)),
            // Outside an edge.
            (v(1.3, 0.5, 1.4), 0.5, v(1.0, 0.5, 1.0), v(0.6, 0.0, 0.8)),
            (
                v(-0.1, -0.1, 0.5),
                0.1 * s2,
                v(0.0, 0.0, 0.5),
                v(-1.0, -1.0, 0.0) / s2,
            ),
            // Outside a corner.
            (
                v(1.2, 1.2, 1.2),
                0.2 * s3,
                v(1.0, 1.0, 1.0),
                V3::repeat(1.0) / s3,
            ),
            (
                v(-1.0, -2.0, 3.0),
                3.0,
                v(0.0, 0.0, 1.0),
                v(-1.0, -2.0, 2.0) / 3.0,
            ),
            // On the surface: face, edge and corner pseudo-normals.
            (v(0.5, 0.5, 1.0), 0.0, v(0.5, 0.5, 1.0), v(0.0, 0.0, 1.0)),
            (
                v(0.25, 0.75, 0.0),
                0.0,
                v(0.25, 0.75, 0.0),
                v(0.0, 0.0, -1.0),
            ),
            (
                v(1.0, 0.5, 1.0),
                0.0,
                v(1.0, 0.5, 1.0),
                v(1.0, 0.0, 1.0) / s2,
            ),
            (
                v(1.0, 1.0, 1.0),
                0.0,
                v(1.0, 1.0, 1.0),
                V3::repeat(1.0) / s3,
            ),
            (
                v(0.0, 1.0, 0.0),
                0.0,
                v(0.0, 1.0, 0.0),
                v(-1.0, 1.0, -1.0) / s3,
            ),
        ];
        for (pt, d, q, n) in cases {
            let r = m.closest(&pt);
            assert!(
                (r.distance - d).abs() < 1e-6,
                "{pt:?}: distance {} vs {d}",
                r.distance
            );
            assert!((m.signed_distance(&pt) - d).abs() < 1e-6);
            assert!(
                close(&r.closest, &q, 1e-6),
                "{pt:?}: closest {:?} vs {q:?}",
                r.closest
            );
            assert!(
                close(&r.normal, &n, 1e-5),
                "{pt:?}: normal {:?} vs {n:?}",
                r.normal
            );
        }
        let c = m.closest(&V3::repeat(0.5));
        assert!((c.distance + 0.5).abs() < 1e-6);
        assert!((c.normal.norm() - 1.0).abs() < 1e-6 && c.normal.abs().max() > 0.999);
        assert!(m.contains(&V3::repeat(0.5)));
        assert!(!m.contains(&v(1.5, 0.5, 0.5)));
        let nan = m.closest(&v(f32::NAN, 0.0, 0.0));
        assert!(nan.distance.is_nan());
    }

    #[test]
    fn cube_random_against_analytic() {
        let (p, i) = cube();
        let m = TriMesh::new(&p, &i).unwrap();
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for _ in 0..5000 {
            let pt = rng.in_box(-0.75, 1.75);
            let r = m.closest(&pt);
            let exact = cube_sdf(&pt);
            // The cube is represented exactly; only f32 rounding remains.
            assert!(
                (r.distance - exact).abs() < 2e-6,
                "{pt:?}: {} vs {exact}",
                r.distance
            );
            assert!((r.normal.norm() - 1.0).abs() < 1e-5);
            // Pushing out along the normal by -distance lands on the closest point.
            assert!(close(&(pt - r.normal * r.distance), &r.closest, 1e-5));
            assert!(
                cube_sdf(&r.closest).abs() < 1e-6,
                "closest point off the surface"
            );
        }
    }

    #[test]
    fn sphere_within_faceting_error() {
        let r = 2.0f64;
        let (p, i) = icosphere(3, r);
        let m = TriMesh::new(&p, &i).unwrap();
        assert_eq!(m.triangle_count(), 1280);
        // The mesh is a convex polytope with vertices on the sphere, so
        // B(r_in) <= mesh <= B(r_out) and, since signed distance is monotone under inclusion,
        // |p| - r_out <= sd(p) <= |p| - r_in, with r_in the smallest face-plane distance from
        // the centre. For level 3 and R = 2, R - r_in is 9.06e-3 (0.45% of R); asserted below.
        let r_out = p.iter().map(|q| d3(q).norm()).fold(0.0, f64::max);
        let r_in = i
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| d3(&p[t[k] as usize]));
                a.dot(&(b - a).cross(&(c - a)).normalize()).abs()
            })
            .fold(f64::INFINITY, f64::min);
        let facet = r - r_in;
        assert!(facet > 8e-3 && facet < 1e-2, "faceting error {facet}");
        assert!((r_out - r).abs() < 1e-6);
        let tol = 1e-5; // f32 rounding at |p| <= 6
        let mut rng = Rng(42);
        for _ in 0..4000 {
            let pt = rng.in_box(-3.0, 3.0);
            let len = d3(&pt).norm();
            let sd = f64::from(m.signed_distance(&pt));
            assert!(
                sd >= len - r_out - tol && sd <= len - r_in + tol,
                "{pt:?}: sd {sd}, analytic {} (faceting {facet})",
                len - r
            );
            if len > 0.5 * r {
                let n = m.closest(&pt).normal;
                assert!(n.dot(&(pt / len as f32)) > 0.99, "{pt:?}: normal {n:?}");
            }
        }
        assert!((f64::from(m.signed_distance(&V3::zeros())) + r_in).abs() < tol);
    }

    fn sign_agreement(p: &[V3], i: &[u32], lo: f32, hi: f32, n: usize, seed: u64) {
        let m = TriMesh::new(p, i).unwrap();
        let mut rng = Rng(seed);
        let (mut tested, mut inside) = (0, 0);
        for _ in 0..n {
            let pt = rng.in_box(lo, hi);
            let sd = m.signed_distance(&pt);
            if sd.abs() < 1e-4 {
                continue;
            }
            tested += 1;
            let c = m.contains(&pt);
            inside += c as usize;
            assert_eq!(sd < 0.0, c, "{pt:?}: sd {sd} but contains = {c}");
        }
        assert!(
            tested > n * 9 / 10 && inside > n / 20,
            "{tested} tested, {inside} inside"
        );
    }

    #[test]
    fn sign_agrees_with_winding_number() {
        let (p, i) = cube();
        sign_agreement(&p, &i, -0.5, 1.5, 2000, 7);
        let (p, i) = icosphere(2, 1.0);
        sign_agreement(&p, &i, -1.5, 1.5, 2000, 8);
        // Regular tetrahedron: acute (70.5 degree) dihedral edges.
        let p = vec![
            v(1.0, 1.0, 1.0),
            v(1.0, -1.0, -1.0),
            v(-1.0, 1.0, -1.0),
            v(-1.0, -1.0, 1.0),
        ];
        sign_agreement(
            &p,
            &[0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2],
            -1.3,
            1.3,
            2000,
            12,
        );
        // Non-convex, genus 1, with saddle vertices and concave edges.
        let (p, i) = torus(1.0, 0.4, 24, 12);
        sign_agreement(&p, &i, -1.5, 1.5, 2000, 9);
        // Sharp concave edges and corner, where face normals alone give the wrong sign;
        // also inverted, so the flipped pseudo-normals are exercised.
        let (p, i) = notched_block();
        sign_agreement(&p, &i, -0.5, 2.5, 3000, 10);
        let inv: Vec<u32> = i.chunks_exact(3).flat_map(|t| [t[0], t[2], t[1]]).collect();
        assert!(TriMesh::new(&p, &inv).unwrap().flipped);
        sign_agreement(&p, &inv, -0.5, 2.5, 3000, 11);
    }

    #[test]
    fn notched_block_analytic() {
        let (p, i) = notched_block();
        let m = TriMesh::new(&p, &i).unwrap();
        assert!(!m.flipped);
        assert_eq!(m.triangle_count(), 2 * 24);
        // The solid is [0,2]^3 minus [1,2]^3; near the notch the distance is easy by hand.
        let s2 = 2f32.sqrt();
        let cases = [
            // Inside, nearest to the concave corner (1, 1, 1) or its edges.
            (v(0.9, 0.9, 0.9), -0.1 * 3f32.sqrt()),
            (v(0.8, 0.9, 1.5), -0.05f32.sqrt()),
            (v(1.5, 0.7, 0.8), -0.13f32.sqrt()),
            (v(0.9, 0.9, 1.5), -0.1 * s2),
            // Outside, in the notch: nearest to one of its three faces.
            (v(1.2, 1.3, 1.5), 0.2),
            (v(1.5, 1.5, 1.5), 0.5),
            // Outside beyond an outer edge and an outer corner.
            (v(2.1, -0.1, 0.5), 0.1 * s2),
            (v(-1.0, -1.0, -1.0), 3f32.sqrt()),
        ];
        for (pt, d) in cases {
            let sd = m.signed_distance(&pt);
            assert!((sd - d).abs() < 1e-6, "{pt:?}: {sd} vs {d}");
            assert_eq!(m.contains(&pt), d < 0.0, "{pt:?}");
        }
        // On the concave edge x = y = 1 and at the concave corner: pseudo-normals point out into the notch.
        let n = m.closest(&v(1.0, 1.0, 1.5)).normal;
        assert!(close(&n, &(v(1.0, 1.0, 0.0) / s2), 1e-5), "{n:?}");
        let n = m.closest(&V3::repeat(1.0)).normal;
        assert!(close(&n, &(V3::repeat(1.0) / 3f32.sqrt()), 1e-5), "{n:?}");
    }

    #[test]
    fn bvh_matches_brute_force() {
        let (p, i) = torus(1.0, 0.3, 24, 12);
        brute_force(&p, &i, -1.6, 1.6);
        let (p, i) = notched_block();
        brute_force(&p, &i, -0.5, 2.5);
    }

    fn brute_force(p: &[V3], i: &[u32], lo: f32, hi: f32) {
        let m = TriMesh::new(p, i).unwrap();
        let tris: Vec<[D3; 3]> = i
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| d3(&p[t[k] as usize])))
            .collect();
        let mut rng = Rng(99);
        for _ in 0..700 {
            let pt = rng.in_box(lo, hi);
            let pd = d3(&pt);
            let brute = tris
                .iter()
                .map(|[a, b, c]| ref_tri_dist(&pd, a, b, c))
                .fold(f64::INFINITY, f64::min);
            let sd = f64::from(m.signed_distance(&pt));
            assert!((sd.abs() - brute).abs() < 1e-5, "{pt:?}: {sd} vs {brute}");
        }
    }

    #[test]
    fn inward_cube_is_flipped() {
        let (p, i) = cube();
        let out = TriMesh::new(&p, &i).unwrap();
        let inv: Vec<u32> = i.chunks_exact(3).flat_map(|t| [t[0], t[2], t[1]]).collect();
        let m = TriMesh::new(&p, &inv).unwrap();
        assert!(m.flipped);
        cube_points(&m);
        let mut rng = Rng(5);
        for _ in 0..2000 {
            let pt = rng.in_box(-0.5, 1.5);
            let (a, b) = (out.closest(&pt), m.closest(&pt));
            assert!((a.distance - b.distance).abs() < 1e-6);
            assert!((b.distance - cube_sdf(&pt)).abs() < 2e-6);
            if a.distance.abs() > 1e-4 {
                assert!(close(&a.normal, &b.normal, 1e-4), "{pt:?}");
            }
        }
        assert!(m.contains(&V3::repeat(0.5)));
    }

    #[test]
    fn rejects_empty_and_bad_counts() {
        let (p, i) = cube();
        assert!(err_msg(TriMesh::new(&p, &[])).contains("empty"));
        assert!(err_msg(TriMesh::new(&[], &i)).contains("empty"));
        assert!(err_msg(TriMesh::new(&p, &i[..35])).contains("multiple of 3"));
    }

    #[test]
    fn rejects_index_out_of_range() {
        let (p, mut i) = cube();
        i[7] = 8;
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(
            msg.contains("triangle 2") && msg.contains("vertex 8"),
            "{msg}"
        );
        assert!(msg.contains("out of range"), "{msg}");
    }

    #[test]
    fn rejects_nan_position() {
        let (mut p, i) = cube();
        p[5].y = f32::NAN;
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(msg.contains("vertex 5") && msg.contains("finite"), "{msg}");
        p[5].y = f32::INFINITY;
        assert!(err_msg(TriMesh::new(&p, &i)).contains("vertex 5"));
    }

    #[test]
    fn rejects_degenerate() {
        let (mut p, mut i) = cube();
        i[4] = i[3]; // triangle 1 becomes (0, 0, 1)
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(
            msg.contains("triangle 1") && msg.contains("degenerate"),
            "{msg}"
        );

        let (_, mut i) = cube();
        p.push(v(0.5, 0.0, 0.0)); // collinear with vertices 0 and 1
        i.extend([0, 8, 1]);
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(
            msg.contains("triangle 12") && msg.contains("degenerate"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_open_mesh() {
        let (p, i) = cube();
        let msg = err_msg(TriMesh::new(&p, &i[3..]));
        assert!(
            msg.contains("open mesh") && msg.contains("1 triangle"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_non_manifold_edge() {
        // A duplicated triangle: its edges are used three times.
        let (p, mut i) = cube();
        i.extend_from_within(0..3);
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(
            msg.contains("not manifold") && msg.contains("edge (0, 2) is used by 3 triangles"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_edge_shared_by_two_solids() {
        let p = vec![
            v(0.0, 0.0, 0.0),
            v(1.0, 0.0, 0.0),
            v(0.0, 1.0, 0.0),
            v(0.0, 0.0, 1.0),
            v(0.0, -1.0, 0.0),
            v(0.0, 0.0, -1.0),
        ];
        // Tetrahedron (0, 1, 2, 3) and its copy rotated 180 degrees about x share edge (0, 1),
        // which is then used four times with consistent orientation.
        let tet = |a: u32, b: u32, c: u32, d: u32| [a, c, b, a, b, d, a, d, c, b, c, d];
        let first = tet(0, 1, 2, 3);
        assert!(TriMesh::new(&p, &first).is_ok());
        let mut i = first.to_vec();
        i.extend(tet(0, 1, 4, 5));
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(
            msg.contains("not manifold") && msg.contains("edge (0, 1) is used by 4 triangles"),
            "{msg}"
        );
    }

    #[test]
    fn rejects_pinched_vertex() {
        // Two cubes sharing only the vertex (1, 1, 1).
        let (mut p, i) = cube();
        let mut idx = i.clone();
        let map: Vec<u32> = (0..8)
            .map(|k| {
                if k == 0 {
                    7
                } else {
                    p.push(p[k] + V3::repeat(1.0));
                    (p.len() - 1) as u32
                }
            })
            .collect();
        idx.extend(i.iter().map(|&k| map[k as usize]));
        let msg = err_msg(TriMesh::new(&p, &idx));
        assert!(msg.contains("not manifold at vertex 7"), "{msg}");
    }

    #[test]
    fn rejects_flipped_triangle() {
        let (p, mut i) = cube();
        i.swap(7, 8); // triangle 2 (4, 5, 7) becomes (4, 7, 5)
        let msg = err_msg(TriMesh::new(&p, &i));
        assert!(msg.contains("inconsistently oriented"), "{msg}");
        assert!(msg.contains("triangles 2 and"), "{msg}");
    }

    #[test]
    fn rejects_zero_volume() {
        let p = vec![v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let msg = err_msg(TriMesh::new(&p, &[0, 1, 2, 0, 2, 1]));
        assert!(msg.contains("no volume"), "{msg}");
    }
}

//! The search tree: flat node arrays plus a `kiddo` k-d tree over positions.
//!
//! Queries are made deterministic independently of the k-d tree's internals: ties in
//! `within` are ordered by (distance, node index), and a node is never inserted at a
//! position that already holds one (which also keeps `kiddo`'s fixed leaf buckets from
//! overflowing on duplicates).

use super::stats::TreeOut;
use kiddo::SquaredEuclidean;
use kiddo::float::kdtree::KdTree;

/// "No parent" marker.
pub const ROOT: u32 = u32::MAX;

/// Nodes in insertion order; node 0 is the root (the start).
pub struct Tree<const K: usize> {
    pub pos: Vec<[f64; 2]>,
    pub parent: Vec<u32>,
    /// Cost from the root along the tree.
    pub cost: Vec<f64>,
    /// Cost of the edge from the parent.
    pub edge_cost: Vec<f64>,
    kd: KdTree<f64, u32, K, 64, u32>,
}

impl<const K: usize> Tree<K> {
    /// A tree holding only its root, indexed under `key` (the position, or a pose embedding).
    pub fn new(root: [f64; 2], key: [f64; K]) -> Self {
        let mut kd = KdTree::new();
        kd.add(&key, 0);
        Self {
            pos: vec![root],
            parent: vec![ROOT],
            cost: vec![0.0],
            edge_cost: vec![0.0],
            kd,
        }
    }

    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adds a node; returns its index.
    pub fn add(&mut self, p: [f64; 2], key: [f64; K], parent: u32, edge_cost: f64) -> u32 {
        let i = self.pos.len() as u32;
        self.pos.push(p);
        self.parent.push(parent);
        self.cost.push(self.cost[parent as usize] + edge_cost);
        self.edge_cost.push(edge_cost);
        self.kd.add(&key, i);
        i
    }

    /// Gives node `i` a new parent and edge cost (its descendants need
    /// [`Tree::refresh_cost`] afterwards).
    pub fn reparent(&mut self, i: u32, parent: u32, edge_cost: f64) {
        let i = i as usize;
        self.parent[i] = parent;
        self.edge_cost[i] = edge_cost;
        self.cost[i] = self.cost[parent as usize] + edge_cost;
    }

    /// Recomputes node `i`'s cost from its parent's.
    pub fn refresh_cost(&mut self, i: u32) {
        let i = i as usize;
        self.cost[i] = self.cost[self.parent[i] as usize] + self.edge_cost[i];
    }

    /// The node nearest to `key` and its squared distance (in key space).
    pub fn nearest(&self, key: &[f64; K]) -> (u32, f64) {
        let n = self.kd.nearest_one::<SquaredEuclidean>(key);
        (n.item, n.distance)
    }

    /// Nodes within `radius` of `key`, nearest first, ties by index.
    pub fn within(&self, key: &[f64; K], radius: f64) -> Vec<(f64, u32)> {
        let mut v: Vec<(f64, u32)> = self
            .kd
            .within_unsorted::<SquaredEuclidean>(key, radius * radius)
            .into_iter()
            .map(|n| (n.distance, n.item))
            .collect();
        v.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v
    }

    /// The `k` nodes nearest to `key`, nearest first, ties by index.
    pub fn nearest_n(&self, key: &[f64; K], k: usize) -> Vec<(f64, u32)> {
        let mut v: Vec<(f64, u32)> = self
            .kd
            .nearest_n::<SquaredEuclidean>(key, k)
            .into_iter()
            .map(|n| (n.distance, n.item))
            .collect();
        v.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        v
    }

    /// Direction of the edge into node `i` (zero for the root).
    pub fn incoming(&self, i: u32) -> [f64; 2] {
        let p = self.parent[i as usize];
        if p == ROOT {
            return [0.0, 0.0];
        }
        let (a, b) = (self.pos[p as usize], self.pos[i as usize]);
        [b[0] - a[0], b[1] - a[1]]
    }

    /// Node indices from the root to `i`.
    pub fn branch(&self, i: u32) -> Vec<u32> {
        let mut v = vec![i];
        let mut c = i;
        while self.parent[c as usize] != ROOT {
            c = self.parent[c as usize];
            v.push(c);
        }
        v.reverse();
        v
    }

    /// The tree for plotting, heights from `z`.
    pub fn export(&self, z: impl Fn([f64; 2]) -> f64) -> TreeOut {
        TreeOut {
            points: self.pos.iter().map(|&p| [p[0], p[1], z(p)]).collect(),
            parent: self
                .parent
                .iter()
                .map(|&p| (p != ROOT).then_some(p))
                .collect(),
        }
    }
}

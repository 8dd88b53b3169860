//! A terrain as jobs share it: the grid, its layers, and the id derived from the
//! grid's content.

use super::grid::Grid;
use super::layers::Layers;
use sha2::{Digest, Sha256};

/// A grid together with its layers and a content-derived id: the unit that jobs share.
#[derive(Debug)]
pub struct Terrain {
    pub id: String,
    pub grid: Grid,
    pub layers: Layers,
}

impl Terrain {
    /// Computes the layers once; every job on this terrain reuses them. The content
    /// id is hashed alongside the layers (the hash is one sequential pass that
    /// would otherwise add to the wall time).
    pub fn new(grid: Grid) -> Self {
        let (id, layers) = rayon::join(|| content_id(&grid), || Layers::compute(&grid));
        Self { id, grid, layers }
    }

    /// As [`Terrain::new`] when the caller has already computed the content id.
    pub fn with_id(id: String, grid: Grid) -> Self {
        let layers = Layers::compute(&grid);
        Self { id, grid, layers }
    }

    /// Heap bytes held (heights and layers), for memory budgets.
    pub fn heap_bytes(&self) -> usize {
        self.grid.len() * std::mem::size_of::<f64>() + self.layers.heap_bytes()
    }
}

/// A stable id from the grid's content: the same heights give the same id.
pub fn content_id(grid: &Grid) -> String {
    let mut h = Sha256::new();
    h.update(b"rover-planner-grid-v1");
    h.update((grid.rows() as u64).to_le_bytes());
    h.update((grid.cols() as u64).to_le_bytes());
    h.update(grid.cell_size().to_le_bytes());
    h.update(grid.origin()[0].to_le_bytes());
    h.update(grid.origin()[1].to_le_bytes());
    // Only georeferenced grids hash their CRS, so ids of local grids are unchanged.
    if let Some(crs) = grid.crs() {
        h.update(b"crs");
        h.update((crs.proj.len() as u64).to_le_bytes());
        h.update(crs.proj.as_bytes());
        h.update(crs.code.as_deref().unwrap_or("").as_bytes());
    }
    // Hash in blocks: one `update` per height costs more than the hashing itself.
    let mut block = Vec::with_capacity(8 * 4096);
    for chunk in grid.heights().chunks(4096) {
        block.clear();
        for z in chunk {
            // All NaNs hash alike: a missing cell is missing whatever its bit pattern.
            let bits = if z.is_nan() { u64::MAX } else { z.to_bits() };
            block.extend_from_slice(&bits.to_le_bytes());
        }
        h.update(&block);
    }
    let digest = h.finalize();
    format!("t-{}", hex::encode(&digest[..12]))
}

/// Whether `id` has the shape [`content_id`] gives (`t-` and 24 hex digits), so
/// that an id from a URL can be used as a file name without further checks.
pub fn is_content_id(id: &str) -> bool {
    id.len() == 26
        && id.starts_with("t-")
        && id[2..]
            .bytes()
            .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn content_ids_are_stable_and_well_formed() {
        let g = Grid::new(1, 2, 1.0, [0.0, 0.0], vec![1.0, f64::NAN]).unwrap();
        let id = content_id(&g);
        assert!(is_content_id(&id), "{id}");
        // Another NaN bit pattern is the same missing cell.
        let g2 = Grid::new(1, 2, 1.0, [0.0, 0.0], vec![1.0, -f64::NAN]).unwrap();
        assert_eq!(id, content_id(&g2));
        let g3 = Grid::new(1, 2, 1.0, [0.0, 0.0], vec![1.0, 2.0]).unwrap();
        assert_ne!(id, content_id(&g3));
        for bad in [
            "",
            "t-",
            "../../etc/passwd",
            "t-ABCDEF0123456789abcdef01",
            "x-0123456789abcdef01234567",
        ] {
            assert!(!is_content_id(bad), "{bad}");
        }
    }
}

//! What the ground is: height grids, where they come from, and the layers derived
//! from them. Knows nothing of planning, jobs or HTTP.

pub mod generate;
pub mod grid;
pub mod layers;
pub mod source;

pub use generate::GeneratorSpec;
pub use grid::{Grid, GridError};
pub use layers::Layers;
pub use source::{GridJson, TerrainError, TerrainSpec};

use sha2::{Digest, Sha256};

/// A grid together with its layers and a content-derived id: the unit that jobs share.
#[derive(Debug)]
pub struct Terrain {
    pub id: String,
    pub grid: Grid,
    pub layers: Layers,
}

impl Terrain {
    /// Computes the layers once; every job on this terrain reuses them.
    pub fn new(grid: Grid) -> Self {
        Self::with_id(content_id(&grid), grid)
    }

    /// As [`Terrain::new`] when the caller has already computed the content id.
    pub fn with_id(id: String, grid: Grid) -> Self {
        let layers = Layers::compute(&grid);
        Self { id, grid, layers }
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
    for z in grid.heights() {
        // All NaNs hash alike: a missing cell is missing whatever its bit pattern.
        let bits = if z.is_nan() { u64::MAX } else { z.to_bits() };
        h.update(bits.to_le_bytes());
    }
    let digest = h.finalize();
    format!("t-{}", hex::encode(&digest[..12]))
}

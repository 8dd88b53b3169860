//! What the ground is: height grids, where they come from, and the layers derived
//! from them. Knows nothing of planning, jobs or HTTP.

mod content;
pub mod crs;
pub mod fuzzing;
pub mod generate;
pub mod grid;
pub mod io;
pub mod layers;
pub mod source;
pub mod stats;

pub use content::{Terrain, content_id, is_content_id};
pub use generate::GeneratorSpec;
pub use grid::{Grid, GridError};
pub use io::FileFormat;
pub use layers::Layers;
pub use source::{EncodedTerrain, GridJson, TerrainError, TerrainSpec, import};
pub use stats::TerrainStats;

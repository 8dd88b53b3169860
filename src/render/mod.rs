//! Pictures and files for people and ground stations: figures (terrain and
//! result maps with axes, colour bar, scale bar, north arrow, legend, the
//! elevation/slope profile and simulation traces; cost maps; a benchmark's box
//! plots) as PNG and SVG,
//! drawn with plotters in a font shipped as bytes; GeoJSON, GPX and KML.
//! Pure: knows terrain, plan and rover products, nothing of jobs or HTTP.

pub mod boxplot;
pub mod cost_map;
mod font;
pub mod frame;
pub mod furniture;
pub mod geo;
pub mod geojson;
pub mod isochrone;
pub mod layout;
pub mod map;
pub mod panels;
mod raster;
pub mod shade;
pub mod ticks;

pub use layout::{Layout, MAX_SIDE, MIN_SIDE, Rect, world_file};
pub use map::{Colour, MapOptions, Overlay, map_png, map_svg};
pub use shade::{GOAL, MISSING, PATH, START};

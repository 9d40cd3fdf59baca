//! Time-series figures: drawn once as SVG, and the PNG rasterized from that SVG (resvg,
//! with the embedded font) at twice its size, so that the two are the same picture.

mod curves;
mod draw;
mod figure;
mod layout;
mod pdf;
mod raster;
mod save;

pub use curves::{CurveStyle, Dash, MARKERS, Marker, curve_styles, tick_label};
pub use draw::{Frame, render_svg};
pub use figure::{Figure, PALETTE, Series, Style, curve_color, line};
pub use layout::{FONT_FAMILY, PNG_MIN_WIDTH, PNG_SCALE};
pub use pdf::pdf;
pub use raster::rasterize;
pub use save::save;

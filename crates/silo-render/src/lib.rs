//! silo-render: pictures, movies and ParaView files of a 2D silo.
//!
//! Knows nothing of the simulator: it draws a plain [`Frame`] (grain
//! positions, velocities, the base, the outlet and the detected arch).
//!
//! - Snapshots: [`render_png`], [`render_svg`], [`render_rgb`] of one frame
//!   or several side by side (one shared scale and colour bar).
//! - Movies: [`MovieWriter`] (GIF, and MP4 through ffmpeg when available).
//! - ParaView: [`write_vtp`] and [`PvdWriter`].
//!
//! Colour: viridis of the grain speed. By default the speed is relative to
//! the free-fall speed over one diameter, |v| / sqrt(Gamma g d), on a
//! linear axis fixed at [0, 1]: silos under different gravity are then
//! comparable, a movie's colours mean the same in every frame, and a
//! pile at rest (a clog) looks at rest. [`RenderOptions::clogged`] gives a
//! log axis over [1e-8, 1] to show the residual creep of a clogged pile.

mod colour;
mod frame;
mod movie;
mod options;
mod raster;
mod scene;
mod svg;
mod text;
mod vtk;

pub use colour::{speed_value, ColourMap, ColourNorm, ColourRange, Rgb, SpeedScale, SpeedUnit};
pub use frame::{Frame, Grain, FIXED_DIAMETER, MM_PER_S_PER_D_TAU, TAU_SECONDS};
pub use movie::{ffmpeg_available, MovieOptions, MovieWriter};
pub use options::{RenderOptions, View};
pub use raster::{render_png, render_rgb, write_png};
pub use scene::{
    layout, Layout, PanelGeometry, ARCH_COLOUR, FIXED_COLOUR, OUTLET_COLOUR, WALL_COLOUR,
};
pub use svg::{render_svg, svg_string};
pub use vtk::{vtp_string, write_vtp, PvdWriter};

//! What to draw and how.

use crate::colour::{ColourMap, ColourRange, SpeedScale, SpeedUnit};
use serde::{Deserialize, Serialize};

/// Region of the silo shown in each panel (grain diameters).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum View {
    /// The whole silo: both walls, from just below the base (the outlet
    /// marker and grains falling out) up to the top of the highest grain.
    #[default]
    Full,
    /// The bottom of the silo around the outlet: `half_width` either side of
    /// the centre line x = W/2, from below the base up to y = `height`.
    Outlet { half_width: f64, height: f64 },
    /// An explicit window.
    Window { x0: f64, x1: f64, y0: f64, y1: f64 },
}

impl View {
    /// Bottom region: 12 d wide and 10 d high around the outlet.
    pub fn outlet() -> Self {
        View::Outlet {
            half_width: 6.0,
            height: 10.0,
        }
    }
}

/// Options of a snapshot (and of every frame of a movie).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderOptions {
    /// Image width in pixels (honoured exactly).
    pub width: u32,
    /// Image height in pixels (honoured exactly).
    pub height: u32,
    pub view: View,
    pub colour_map: ColourMap,
    /// Colour by |v| in d/tau or by |v| / sqrt(Gamma g d) (default).
    pub speed_unit: SpeedUnit,
    /// Linear (default) or log colour axis.
    pub scale: SpeedScale,
    /// Colour axis range (default fixed [0, 1]).
    pub range: ColourRange,
    /// Draw the colour bar.
    pub colour_bar: bool,
    /// Second axis on the colour bar in mm/s (d = 1 mm, g = 9.81 m/s²),
    /// where it is defined (see `ColourNorm::mm_per_s_factor`).
    pub lab_units: bool,
    /// Draw the fixed base grains (grey).
    pub show_fixed: bool,
    /// Draw the side walls.
    pub show_walls: bool,
    /// Mark the outlet span below the base.
    pub show_outlet: bool,
    /// Ring the arch grains in red.
    pub highlight_arch: bool,
    /// Caption over each panel: D, Gamma, t.
    pub caption: bool,
    /// Title over the whole image.
    pub title: Option<String>,
    /// Font size in pixels (em size); default scales with the image.
    pub font_px: Option<f32>,
    pub background: [u8; 3],
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 800,
            height: 1000,
            view: View::Full,
            colour_map: ColourMap::Viridis,
            speed_unit: SpeedUnit::Gravity,
            scale: SpeedScale::Linear,
            range: ColourRange::default(),
            colour_bar: true,
            lab_units: true,
            show_fixed: true,
            show_walls: true,
            show_outlet: true,
            highlight_arch: true,
            caption: true,
            title: None,
            font_px: None,
            background: [255, 255, 255],
        }
    }
}

impl RenderOptions {
    /// Default options at a given pixel size.
    pub fn sized(width: u32, height: u32) -> Self {
        RenderOptions {
            width,
            height,
            ..Default::default()
        }
    }

    /// Options for looking at a clogged (resting) pile: log colour axis of
    /// |v| / sqrt(Gamma g d) over eight decades, [1e-8, 1], so residual
    /// creep is visible while the scale still shows how far it is from flow.
    pub fn clogged(width: u32, height: u32) -> Self {
        RenderOptions {
            scale: SpeedScale::Log,
            range: ColourRange::Fixed {
                min: 1e-8,
                max: 1.0,
            },
            ..Self::sized(width, height)
        }
    }
}

//! Lean rendering for software renderers (SwiftShader in a browser without a usable GPU,
//! llvmpipe or lavapipe on Linux). There every shaded pixel costs — a painted panel far more
//! than the label on it — and so do the thin anti-aliasing strips along every line (the e2e
//! test reports the frame rates of both looks). The lean look
//! leaves the panels and the plot areas to the clear colour (the panel colour), draws shapes
//! without feathering, the plots with fewer points, and the 3D view without multisampling,
//! with coarser meshes and ribbons, at half resolution while frames miss 40 ms. A GPU keeps
//! the full look.

use egui::{Color32, Visuals};

/// How the app is drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Rendering {
    /// Lean on a software renderer, full on a GPU.
    #[default]
    Auto,
    /// Panels and plot backgrounds painted, the 3D view multisampled.
    Full,
    /// The clear colour as the panels' and plots' background, no multisampling.
    Lean,
}

impl Rendering {
    /// Every choice with its name in links and on the command line.
    pub const NAMES: [(&'static str, Rendering); 3] = [
        ("auto", Rendering::Auto),
        ("full", Rendering::Full),
        ("lean", Rendering::Lean),
    ];

    /// Whether to draw lean, on an adapter that `software` says is a software renderer
    /// (`None`: no wgpu adapter at all).
    pub fn is_lean(self, software: Option<bool>) -> bool {
        match self {
            Rendering::Auto => software.unwrap_or(false),
            Rendering::Full => false,
            Rendering::Lean => true,
        }
    }
}

/// The graphics API a link asks for in the browser (`backend=auto|webgl|webgpu`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Backend {
    /// WebGPU where the browser offers an adapter, WebGL2 otherwise (eframe's choice).
    #[default]
    Auto,
    /// WebGL2 even where WebGPU is offered.
    WebGl,
    /// WebGPU; WebGL2, with a notice, where the browser offers none.
    WebGpu,
}

impl Backend {
    /// Every choice with its name in links.
    pub const NAMES: [(&'static str, Backend); 3] = [
        ("auto", Backend::Auto),
        ("webgl", Backend::WebGl),
        ("webgpu", Backend::WebGpu),
    ];

    /// The wgpu backends eframe may pick from (it prefers WebGPU among them).
    pub fn wgpu_backends(self) -> eframe::wgpu::Backends {
        use eframe::wgpu::Backends;
        match self {
            Backend::Auto | Backend::WebGpu => Backends::BROWSER_WEBGPU | Backends::GL,
            Backend::WebGl => Backends::GL,
        }
    }

    /// What the user is told when the adapter in use (`used`, `adapter` its summary) is not
    /// the one asked for: a browser without WebGPU, or the desktop app (Vulkan, Metal, DX12).
    pub fn unmet(self, used: Option<eframe::wgpu::Backend>, adapter: &str) -> Option<String> {
        use eframe::wgpu::Backend as Used;
        let (name, wanted) = match self {
            Backend::Auto => return None,
            Backend::WebGl => ("webgl", Used::Gl),
            Backend::WebGpu => ("webgpu", Used::BrowserWebGpu),
        };
        (used != Some(wanted)).then(|| {
            format!(
                "The link's backend = {name} is not available here (it applies to a browser that offers it): drawing with {adapter}."
            )
        })
    }
}

/// The wgpu backend of `cc`'s adapter (`None` without wgpu).
pub fn backend_used(cc: &eframe::CreationContext<'_>) -> Option<eframe::wgpu::Backend> {
    Some(cc.wgpu_render_state.as_ref()?.adapter.get_info().backend)
}

/// Whether `cc`'s wgpu adapter renders in software (`None` without wgpu): a CPU device (wgpu
/// says so for llvmpipe, lavapipe and SwiftShader under WebGL, and for a browser's fallback
/// WebGPU adapter).
pub fn software_adapter(cc: &eframe::CreationContext<'_>) -> Option<bool> {
    let state = cc.wgpu_render_state.as_ref()?;
    Some(state.adapter.get_info().device_type == eframe::wgpu::DeviceType::Cpu)
}

/// The graphics backend and adapter of `cc`, e.g. "Gl: ANGLE (…SwiftShader…)" or
/// "BrowserWebGpu: …" ("none" without wgpu).
pub fn adapter_summary(cc: &eframe::CreationContext<'_>) -> String {
    cc.wgpu_render_state
        .as_ref()
        .map_or("none".into(), |state| {
            let info = state.adapter.get_info();
            format!("{:?}: {} ({:?})", info.backend, info.name, info.device_type)
        })
}

/// The panel colour of `visuals`' theme as drawn by the full look.
fn panel_colour(visuals: &Visuals) -> Color32 {
    if visuals.dark_mode {
        Visuals::dark().panel_fill
    } else {
        Visuals::light().panel_fill
    }
}

/// Sets up the look: when `lean`, the panels are left unpainted in both themes (the clear
/// colour shows through) and shapes are drawn without feathering (a software rasterizer pays
/// for every thin anti-aliasing strip along the plots' lines; text is unchanged). Feathering
/// is set either way, because egui keeps it with the saved state.
pub fn set_look(ctx: &egui::Context, lean: bool) {
    ctx.tessellation_options_mut(|o| o.feathering = !lean);
    if lean {
        ctx.all_styles_mut(|style| style.visuals.panel_fill = Color32::TRANSPARENT);
        ctx.data_mut(|d| d.insert_temp(lean_id(), true));
    }
}

/// The frame's clear colour: the panel colour when lean, else eframe's default.
pub fn clear_colour(visuals: &Visuals, lean: bool) -> [f32; 4] {
    if lean {
        panel_colour(visuals).to_normalized_gamma_f32()
    } else {
        Color32::from_rgba_unmultiplied(12, 12, 12, 180).to_normalized_gamma_f32()
    }
}

/// Whether the plots should leave their background unpainted.
pub fn is_lean(ctx: &egui::Context) -> bool {
    ctx.data(|d| d.get_temp(lean_id()).unwrap_or(false))
}

/// Frame time above which the lean 3D view drops to half resolution, s (25 frames/s).
const FRAME_BUDGET_SECS: f64 = 0.04;
/// Frame time below which it goes back to full resolution, s: four times the view's pixels
/// must still fit the budget.
const FRAME_ROOM_SECS: f64 = 0.022;
/// Frames measured before the resolution may change (start-up frames are slow anyway).
const SETTLE_FRAMES: u32 = 30;

/// How this window is drawn: lean or full, on which adapter, and the lean 3D view's
/// resolution.
pub struct Look {
    /// Drawn lean.
    pub lean: bool,
    /// The graphics backend and adapter ([`adapter_summary`]).
    pub adapter: String,
    resolution: Resolution,
}

impl Look {
    /// The look `rendering` asks for on the adapter eframe gave `cc`, installed in its
    /// context; why `backend` was not met, if it was not.
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        rendering: Rendering,
        backend: Backend,
    ) -> (Self, Option<String>) {
        let adapter = adapter_summary(cc);
        let unmet = backend.unmet(backend_used(cc), &adapter);
        let lean = rendering.is_lean(software_adapter(cc));
        set_look(&cc.egui_ctx, lean);
        let look = Self {
            lean,
            adapter,
            resolution: Resolution::default(),
        };
        (look, unmet)
    }

    /// The lean 3D view's resolution after a frame `interval_secs` long ([`Resolution`]);
    /// `None` when drawn in full.
    pub fn scale(&mut self, interval_secs: f64) -> Option<f32> {
        self.lean.then(|| self.resolution.update(interval_secs))
    }
}

/// The lean 3D view's resolution: half when the frames miss the budget, full again when
/// there is room. Frames longer than a quarter second (a paused app waking up) do not count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Smoothed frame interval, s, and the frames it has seen.
    interval_secs: f64,
    frames: u32,
    /// The 3D target's share of the view's pixels per axis.
    pub scale: f32,
}

impl Default for Resolution {
    fn default() -> Self {
        Self {
            interval_secs: 0.0,
            frames: 0,
            scale: 1.0,
        }
    }
}

impl Resolution {
    /// Takes a frame of `frame_secs` into account; returns the scale to draw at.
    pub fn update(&mut self, frame_secs: f64) -> f32 {
        if frame_secs.is_finite() && frame_secs > 0.0 && frame_secs < 0.25 {
            self.interval_secs = 0.9 * self.interval_secs + 0.1 * frame_secs;
            self.frames = self.frames.saturating_add(1);
            if self.frames < SETTLE_FRAMES {
                return self.scale;
            }
            if self.interval_secs > FRAME_BUDGET_SECS {
                self.scale = 0.5;
            } else if self.interval_secs < FRAME_ROOM_SECS {
                self.scale = 1.0;
            }
        }
        self.scale
    }
}

fn lean_id() -> egui::Id {
    egui::Id::unique("sphere-lab-lean-rendering")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_frames_halve_the_resolution_and_fast_ones_restore_it() {
        let mut r = Resolution::default();
        for _ in 0..SETTLE_FRAMES - 1 {
            assert_eq!(r.update(0.2), 1.0, "start-up frames do not count");
        }
        assert_eq!(r.update(0.2), 0.5);
        for _ in 0..10 {
            assert_eq!(r.update(1.0), 0.5, "a paused app waking up is not a frame");
        }
        let restored = (0..100).map(|_| r.update(0.016)).last();
        assert_eq!(restored, Some(1.0));
        assert_eq!(r.update(0.04), 1.0, "one slower frame does not halve it");
    }

    #[test]
    fn auto_is_lean_only_on_a_software_renderer() {
        assert!(Rendering::Auto.is_lean(Some(true)));
        assert!(!Rendering::Auto.is_lean(Some(false)));
        assert!(!Rendering::Auto.is_lean(None));
        assert!(Rendering::Lean.is_lean(Some(false)));
        assert!(!Rendering::Full.is_lean(Some(true)));
    }

    #[test]
    fn a_backend_not_given_is_named() {
        use eframe::wgpu::Backend as Used;
        assert_eq!(Backend::Auto.unmet(Some(Used::Vulkan), "Vulkan"), None);
        assert_eq!(Backend::WebGl.unmet(Some(Used::Gl), "Gl"), None);
        assert_eq!(
            Backend::WebGpu.unmet(Some(Used::BrowserWebGpu), "BrowserWebGpu"),
            None
        );
        let unmet = Backend::WebGpu
            .unmet(Some(Used::Gl), "Gl: ANGLE")
            .unwrap_or_default();
        assert!(
            unmet.contains("backend = webgpu") && unmet.contains("Gl: ANGLE"),
            "{unmet}"
        );
        assert!(Backend::WebGl.unmet(None, "none").is_some());
        assert!(
            !Backend::WebGl
                .wgpu_backends()
                .contains(eframe::wgpu::Backends::BROWSER_WEBGPU)
        );
    }
}

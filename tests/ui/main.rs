//! UI tests with egui_kittest: the real app, driven through its widgets by their labels. One
//! test binary, a module per subject (the panel, the window's layouts, the 3D view, the plots
//! and compare mode, the timeline and clips, the tools, the lessons); the harness and the
//! helpers they share are here.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

mod accessibility;
mod challenge;
mod drive;
mod layout;
mod lessons;
mod panel;
mod runs;
mod timeline;
mod tools;
mod view3d;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sphere_lab::app::lesson::{self, Class, Quantity};
use sphere_lab::app::platform::Desktop;
use sphere_lab::app::platform::lean::Rendering;
use sphere_lab::app::platform::marks::marked;
use sphere_lab::app::{AppOptions, SphereLabApp};
use sphere_lab::sim::Simulation;
use sphere_lab::sim::feasibility::Feasibility;
use sphere_lab::sim::observer::ObserverKind;
use sphere_lab::sim::observer::paper::paper_error_eigenvalues;
use sphere_lab::sim::params::InputMap;
use sphere_lab::sim::presets::PRESETS;
use sphere_lab::sim::record::{EventKind, StepRecord};

/// The app in a window of `size`, ignoring saved state; with a wgpu render state (lavapipe)
/// when `wgpu`. Drawn full, as on a GPU, unless `options` name a look (lavapipe is a software
/// renderer, on which `auto` draws lean).
fn app(options: AppOptions, size: [f32; 2], wgpu: bool) -> Harness<'static, SphereLabApp> {
    let rendering = match options.rendering {
        Rendering::Auto => Rendering::Full,
        named => named,
    };
    let options = AppOptions {
        fresh: true,
        rendering,
        ..options
    };
    // Frames of 0.1 s of simulated play each (kittest steps 0.25 s by default).
    let builder = Harness::builder().with_size(size).with_step_dt(0.1);
    let builder = if wgpu { builder.wgpu() } else { builder };
    builder.build_eframe(move |cc| SphereLabApp::new(cc, Box::new(Desktop::default()), options))
}

/// The app at 1280 × 800 without a render state.
fn harness(options: AppOptions) -> Harness<'static, SphereLabApp> {
    app(options, [1280.0, 800.0], false)
}

/// The app at 1280 × 800 with a render state.
fn wgpu_harness(options: AppOptions) -> Harness<'static, SphereLabApp> {
    app(options, [1280.0, 800.0], true)
}

/// The app opened with a share-link fragment.
fn linked(fragment: &str) -> Harness<'static, SphereLabApp> {
    harness(AppOptions {
        link: Some(fragment.into()),
        ..AppOptions::default()
    })
}

fn time(h: &Harness<'_, SphereLabApp>) -> f64 {
    h.state().session().simulation().time()
}

fn type_into(h: &mut Harness<'_, SphereLabApp>, label: &str, text: &str) {
    h.get_by_label(label).click();
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label(label).type_text(text);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

/// Runs frames until the background job is over (at most `max_frames`).
fn finish_job(h: &mut Harness<'_, SphereLabApp>, max_frames: usize) {
    for _ in 0..max_frames {
        if h.state().tools().job.is_none() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
        h.run_steps(1);
    }
    panic!("the job did not finish within {max_frames} frames");
}

/// The description of the image called `name`, as a screen reader reads it.
fn image_description(h: &Harness<'_, SphereLabApp>, name: &str) -> String {
    use egui_kittest::kittest::NodeT;
    h.get_by_role_and_label(egui::accesskit::Role::Image, name)
        .accesskit_node()
        .description()
        .unwrap_or_default()
}

fn notice_texts(h: &Harness<'_, SphereLabApp>) -> Vec<String> {
    h.state().notices().iter().map(|n| n.text.clone()).collect()
}

/// Files saved: name and bytes.
type SavedFiles = std::sync::Arc<std::sync::Mutex<Vec<(String, Vec<u8>)>>>;

/// A platform that keeps what the app saves.
#[derive(Default)]
struct Saves(SavedFiles);

impl sphere_lab::app::platform::Platform for Saves {
    fn save_file(&self, name: &str, _: &str, bytes: &[u8]) -> anyhow::Result<Option<String>> {
        self.0.lock().unwrap().push((name.into(), bytes.to_vec()));
        Ok(Some(format!("saved {name}")))
    }
    fn open_file(&self, _: &egui::Context) {}
    fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
    fn take_opened(&self) -> Option<anyhow::Result<sphere_lab::app::platform::OpenedFile>> {
        None
    }
    fn link_base(&self) -> String {
        String::new()
    }
}

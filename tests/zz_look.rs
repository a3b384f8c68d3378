#![allow(clippy::unwrap_used)]
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sphere_lab::app::platform::Desktop;
use sphere_lab::app::{AppOptions, SphereLabApp};
#[test]
fn look() {
    let mut h = Harness::builder().with_size([1280.0, 800.0]).wgpu().build_eframe(|cc| {
        SphereLabApp::new(cc, Box::new(Desktop), AppOptions { fresh: true, ..AppOptions::default() })
    });
    h.run_steps(2);
    h.get_by_label("Compare variants").click();
    h.run_steps(2);
    h.get_by_label("Figs. 10–11 corrected").click();
    h.run_steps(2);
    h.state_mut().advance(3000);
    h.run_steps(3);
    h.render().unwrap().save("/tmp/look-compare.png").unwrap();
    h.get_by_label("Phase portraits").click();
    h.run_steps(3);
    h.render().unwrap().save("/tmp/look-phase.png").unwrap();
}

//! The floating windows: keyboard help, and the scenario JSON paste box.

use egui::RichText;

/// Every key the app answers to, with what it does.
pub const KEYS: [(&str, &str); 13] = [
    ("Space", "play / pause"),
    (".", "step 1 ms"),
    (",", "step 100 ms"),
    ("← / →", "timeline: 10 ms back / on (shift: 100 ms)"),
    (
        "arrows, WASD",
        "drive mode: steer the desired point (a gamepad's stick and the 3D view's joystick too)",
    ),
    ("Home", "timeline: the start"),
    ("End", "timeline: the latest instant (live)"),
    ("R", "reset to t = 0"),
    ("L", "loop on / off"),
    ("+ / −", "speed × 2 / ÷ 2"),
    ("O", "open a scenario file (or drop one on the window)"),
    (
        "N / B",
        "lesson: next / back step (also Page Down / Page Up)",
    ),
    ("H, ?, F1", "this help"),
];

/// The keyboard help, while `open`.
pub fn help_ui(ctx: &egui::Context, open: &mut bool) {
    egui::Window::new("Keyboard")
        .open(open)
        .collapsible(false)
        .show(ctx, |ui| {
            egui::Grid::new("keys").show(ui, |ui| {
                for (key, what) in KEYS {
                    ui.label(RichText::new(key).monospace());
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
}

/// The paste box, while `text` is some: returns the text when "Load" is pressed. Closing the
/// window drops the text.
pub fn paste_ui(ctx: &egui::Context, text: &mut Option<String>) -> Option<String> {
    let editing = text.as_mut()?;
    let mut open = true;
    let mut load = false;
    egui::Window::new("Load scenario JSON")
        .open(&mut open)
        .show(ctx, |ui| {
            ui.label("Paste a scenario (as saved, or from `sphere-lab preset NAME`):");
            egui::ScrollArea::vertical()
                .max_height(300.0)
                .show(ui, |ui| {
                    ui.add(
                        egui::TextEdit::multiline(editing)
                            .code_editor()
                            .desired_rows(12)
                            .desired_width(f32::INFINITY),
                    );
                });
            load = ui.button("Load").clicked();
        });
    let pasted = load.then(|| editing.clone());
    if !open {
        *text = None;
    }
    pasted
}

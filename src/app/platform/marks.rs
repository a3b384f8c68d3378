//! Where the widgets that automated tests click were drawn in the last frame, by name, kept in
//! the context's memory: the page publishes them as markers for the browser test
//! ([`super::diagnostics::Markers`]), the UI tests read them with [`marked`]. A widget that was
//! not drawn is marked [`egui::Rect::NOTHING`].

/// Marks where the widget called `name` was drawn this frame.
pub fn mark(ctx: &egui::Context, name: &str, rect: egui::Rect) {
    ctx.data_mut(|d| d.insert_temp(id(name), rect));
}

/// Where the widget called `name` was drawn last ([`egui::Rect::NOTHING`] if never).
pub fn marked(ctx: &egui::Context, name: &str) -> egui::Rect {
    ctx.data(|d| d.get_temp(id(name)))
        .unwrap_or(egui::Rect::NOTHING)
}

fn id(name: &str) -> egui::Id {
    egui::Id::unique(("sphere-lab-mark", name))
}

/// The widgets the browser test clicks, by their marker names.
pub const BUTTONS: [&str; 8] = [
    "clipToggle",
    "clipTo",
    "clipFormat",
    "clipVp9",
    "clipVp8",
    "clipRecord",
    "drawerToggle",
    "liveTab",
];

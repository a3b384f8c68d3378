//! What the window shows around the views: the tab, and the narrow layout for phones (the
//! panel as a drawer over the views, finger-sized controls).

use super::platform::marks;
use super::tools::jobs::Tool;

/// Below this width, points, the panel becomes a drawer over the views (phones).
pub const NARROW_WIDTH: f32 = 700.0;
/// Height of buttons and fields in the narrow layout, points (a finger's size).
const TOUCH_TARGET: f32 = 32.0;

/// What the central area shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    /// 3D view and time plots.
    Live,
    /// e vs ė per axis, S_x vs S_y.
    Phase,
    /// One of the batch tools' tabs.
    Tool(Tool),
}

/// The tab shown and the layout the window's width calls for.
#[derive(Debug)]
pub struct Screen {
    /// The tab shown.
    pub tab: Tab,
    /// The narrow layout is on (its style applied).
    narrow: bool,
    /// The narrow layout's drawer (the panel) is open.
    drawer_open: bool,
    /// The title of the challenge open when last looked, if any.
    challenge: Option<String>,
}

impl Default for Screen {
    fn default() -> Self {
        Self {
            tab: Tab::Live,
            narrow: false,
            drawer_open: false,
            challenge: None,
        }
    }
}

impl Screen {
    /// Switches between the wide layout and the narrow one when the window's width crosses
    /// [`NARROW_WIDTH`], with the narrow layout's finger-sized controls.
    pub fn fit_width(&mut self, ctx: &egui::Context) {
        let narrow = ctx.content_rect().width() < NARROW_WIDTH;
        if narrow == self.narrow {
            return;
        }
        self.narrow = narrow;
        ctx.all_styles_mut(|style| {
            let spacing = &mut style.spacing;
            let defaults = egui::style::Spacing::default();
            if narrow {
                spacing.interact_size.y = TOUCH_TARGET;
                spacing.button_padding = egui::vec2(10.0, 8.0);
            } else {
                spacing.interact_size.y = defaults.interact_size.y;
                spacing.button_padding = defaults.button_padding;
            }
        });
    }

    /// Whether the narrow layout is on.
    pub fn narrow(&self) -> bool {
        self.narrow
    }

    /// Whether the drawer covers the views (narrow, and open).
    pub fn drawer(&self) -> bool {
        self.narrow && self.drawer_open
    }

    /// The narrow layout's drawer state for the page's marker: "open", "closed", or "" in
    /// the wide layout.
    pub fn drawer_marker(&self) -> &'static str {
        match (self.narrow, self.drawer_open) {
            (false, _) => "",
            (true, false) => "closed",
            (true, true) => "open",
        }
    }

    /// Opens the drawer when a challenge opens (`challenge`: the title of the one open), so
    /// that a phone shows its task, goal and *Check* first, not a robot without a task.
    pub fn follow_challenge(&mut self, challenge: Option<&str>) {
        if challenge == self.challenge.as_deref() {
            return;
        }
        if challenge.is_some() {
            self.drawer_open = true;
        }
        self.challenge = challenge.map(str::to_string);
    }

    /// The bar above the views with the drawer's button, in the narrow layout.
    pub fn drawer_bar_ui(&mut self, ui: &mut egui::Ui) {
        if !self.narrow {
            marks::mark(ui.ctx(), "drawerToggle", egui::Rect::NOTHING);
            return;
        }
        egui::Panel::top("drawer-bar").show(ui, |ui| {
            let label = if self.drawer_open {
                "◀ Views"
            } else {
                "Panel ▶"
            };
            let button = ui.button(label);
            marks::mark(ui.ctx(), "drawerToggle", button.rect);
            if button.clicked() {
                self.drawer_open = !self.drawer_open;
            }
        });
    }
}

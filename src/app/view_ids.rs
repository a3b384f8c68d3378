//! The views a layout, an embed, a lesson step or a link can name: the 3D view, the XY plot
//! and each time plot, with their names in `show=`. A leaf.

use anyhow::bail;

/// The time plots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimePlot {
    /// The path error per axis.
    Error,
    /// The applied torques and their limit.
    Torque,
    /// True and estimated tilts.
    Tilt,
    /// The sliding surfaces and V₂.
    Surface,
    /// What the controller's model misses (slope, resistance, pushes, a wrong robot) against
    /// what the observer's RBF network learned of it.
    Unmodelled,
}

impl TimePlot {
    /// Every time plot, in the order the layouts show them.
    pub const ALL: [TimePlot; 5] = [
        TimePlot::Error,
        TimePlot::Torque,
        TimePlot::Tilt,
        TimePlot::Surface,
        TimePlot::Unmodelled,
    ];

    /// The plot's name in `show=` (and its plot's id).
    pub fn id(self) -> &'static str {
        VIEWS
            .iter()
            .find(|(_, v)| *v == View::Time(self))
            .map_or("time", |(name, _)| name)
    }

    /// The plot's name in menus.
    pub fn label(self) -> &'static str {
        match self {
            TimePlot::Error => "path error",
            TimePlot::Torque => "torque",
            TimePlot::Tilt => "tilt",
            TimePlot::Surface => "sliding surfaces",
            TimePlot::Unmodelled => "unmodelled vs learned (RBF)",
        }
    }
}

/// A view an embed can show.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// The 3D view.
    View3d,
    /// The XY plot.
    Xy,
    /// One of the time plots.
    Time(TimePlot),
}

/// Each view's name in `show=`.
pub const VIEWS: [(&str, View); 7] = [
    ("3d", View::View3d),
    ("xy", View::Xy),
    ("error", View::Time(TimePlot::Error)),
    ("torque", View::Time(TimePlot::Torque)),
    ("tilt", View::Time(TimePlot::Tilt)),
    ("surface", View::Time(TimePlot::Surface)),
    ("unmodelled", View::Time(TimePlot::Unmodelled)),
];

/// The views shown when `show=` is not given.
pub const DEFAULT_VIEWS: [View; 2] = [View::View3d, View::Xy];

/// The views of a `show=` list, in its order (each once).
pub fn parse_views(list: &str) -> anyhow::Result<Vec<View>> {
    let mut views = Vec::new();
    for name in list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let Some((_, view)) = VIEWS.iter().find(|(n, _)| *n == name) else {
            let shown: String = name.chars().take(32).collect();
            let names: Vec<&str> = VIEWS.iter().map(|(n, _)| *n).collect();
            bail!(
                "the link's show = `{shown}` is not a view: one or more of {}",
                names.join(", ")
            );
        };
        if !views.contains(view) {
            views.push(*view);
        }
    }
    if views.is_empty() {
        bail!("the link's show is empty: name one or more views");
    }
    Ok(views)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_time_plot_has_its_own_id() {
        let plots = [
            TimePlot::Error,
            TimePlot::Torque,
            TimePlot::Tilt,
            TimePlot::Surface,
            TimePlot::Unmodelled,
        ];
        let ids: Vec<&str> = plots.iter().map(|p| p.id()).collect();
        assert_eq!(ids, ["error", "torque", "tilt", "surface", "unmodelled"]);
    }

    #[test]
    fn views_parse_and_bad_ones_are_named() {
        assert_eq!(
            parse_views("3d,error, xy,3d").unwrap(),
            [View::View3d, View::Time(TimePlot::Error), View::Xy]
        );
        let e = parse_views("3d,chart").unwrap_err().to_string();
        assert!(e.contains("`chart`") && e.contains("3d, xy, error"), "{e}");
        assert!(parse_views("").is_err());
    }
}

//! The fonts: egui's Ubuntu-Light and icons as they are, with subsets of Hack (monospace)
//! and DejaVu Sans (the math fallback) that `scripts/subset-fonts.py` writes. A subset keeps
//! each glyph it covers exactly as the whole font draws it, at a fraction of the whole font's
//! size in the web module.

use egui::{FontData, FontDefinitions, FontFamily, FontTweak};
use std::sync::Arc;

/// The app's fonts, in egui's default order (a family's first font that has a character
/// draws it), with DejaVu Sans last for the math symbols the others lack.
pub fn definitions() -> FontDefinitions {
    let mut fonts = FontDefinitions::empty();
    let mut add = |name: &str, data: FontData| {
        fonts.font_data.insert(name.to_owned(), Arc::new(data));
    };
    add(
        "Hack",
        FontData::from_static(include_bytes!("../../../assets/fonts/Hack-subset.ttf")),
    );
    add(
        "Ubuntu-Light",
        FontData::from_static(epaint_default_fonts::UBUNTU_LIGHT),
    );
    // egui's own tweak of its icons.
    add(
        "egui-icons",
        FontData::from_static(epaint_default_fonts::EGUI_ICONS).tweak(FontTweak {
            scale: 0.90,
            ..Default::default()
        }),
    );
    add(
        "DejaVuSans",
        FontData::from_static(include_bytes!(
            "../../../assets/fonts/DejaVuSans-subset.ttf"
        )),
    );
    let family = |first: &[&str]| {
        first
            .iter()
            .chain(&["egui-icons", "DejaVuSans"])
            .map(|name| (*name).to_owned())
            .collect()
    };
    fonts
        .families
        .insert(FontFamily::Monospace, family(&["Hack", "Ubuntu-Light"]));
    fonts
        .families
        .insert(FontFamily::Proportional, family(&["Ubuntu-Light"]));
    fonts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every character of the app's sources outside comments: what it may draw.
    fn source_characters() -> std::collections::BTreeSet<char> {
        fn visit(dir: &std::path::Path, chars: &mut std::collections::BTreeSet<char>) {
            for entry in std::fs::read_dir(dir).unwrap().map(Result::unwrap) {
                let path = entry.path();
                if path.is_dir() {
                    visit(&path, chars);
                } else if path.extension().is_some_and(|e| e == "rs") {
                    let text = std::fs::read_to_string(&path).unwrap();
                    let code = text.lines().filter(|l| !l.trim_start().starts_with("//"));
                    chars.extend(code.flat_map(str::chars).filter(|c| !c.is_control()));
                }
            }
        }
        let mut chars = std::collections::BTreeSet::new();
        visit(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
            &mut chars,
        );
        chars
    }

    /// A context with the app's fonts loaded.
    fn context() -> egui::Context {
        let ctx = egui::Context::default();
        ctx.set_fonts(definitions());
        ctx.run_ui(egui::RawInput::default(), |_| {})
            .textures_delta
            .clear();
        ctx
    }

    #[test]
    fn every_character_the_app_writes_has_a_glyph() {
        let ctx = context();
        let chars = source_characters();
        assert!(chars.contains(&'θ') && chars.contains(&'ᵀ'), "{chars:?}");
        for family in [FontFamily::Proportional, FontFamily::Monospace] {
            let font = egui::FontId::new(14.0, family);
            let missing: String =
                ctx.fonts_mut(|f| chars.iter().filter(|c| !f.has_glyph(&font, **c)).collect());
            assert!(missing.is_empty(), "no glyph in {font:?} for {missing:?}");
            let private_use = '\u{F0000}';
            assert!(!ctx.fonts_mut(|f| f.has_glyph(&font, private_use)));
        }
    }

    #[test]
    fn the_monospace_font_draws_numbers_and_json() {
        let ctx = context();
        let width = |c| ctx.fonts_mut(|f| f.glyph_width(&egui::FontId::monospace(14.0), c));
        let digit = width('0');
        for c in "0123456789.-+e{}[]\":, aZ−±×°µ→δτθ".chars() {
            assert_eq!(width(c), digit, "{c:?} is not drawn by Hack");
        }
    }
}

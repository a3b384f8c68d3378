//! The browser edge: start-up on the page's canvas, test markers, downloads, the URL fragment.

use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;

use super::platform::Platform;
use super::{AppOptions, SphereLabApp};

/// The page: `document.body.dataset` markers and downloads.
pub struct Browser;

fn document() -> Option<web_sys::Document> {
    web_sys::window()?.document()
}

impl Platform for Browser {
    fn save_file(&self, name: &str, mime: &str, bytes: &[u8]) -> Result<String, String> {
        let fail = |e: JsValue| format!("download failed: {e:?}");
        let doc = document().ok_or("no document")?;
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type(mime);
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
            .map_err(fail)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(fail)?;
        let anchor: web_sys::HtmlAnchorElement = doc
            .create_element("a")
            .map_err(fail)?
            .dyn_into()
            .map_err(|_| "cannot create a link".to_string())?;
        anchor.set_href(&url);
        anchor.set_download(name);
        anchor.click();
        let _ = web_sys::Url::revoke_object_url(&url);
        Ok(format!("downloaded {name}"))
    }

    fn link_base(&self) -> String {
        web_sys::window()
            .and_then(|w| {
                let l = w.location();
                Some(format!("{}{}", l.origin().ok()?, l.pathname().ok()?))
            })
            .unwrap_or_default()
    }

    fn set_marker(&self, key: &str, value: &str) {
        if let Some(body) = document().and_then(|d| d.body()) {
            let _ = body.dataset().set(key, value);
        }
    }
}

fn show_page_error(message: &str) {
    let Some(doc) = document() else { return };
    if let Some(el) = doc.get_element_by_id("loading") {
        el.remove();
    }
    if let Some(el) = doc.get_element_by_id("error") {
        el.set_text_content(Some(message));
        let _ = el.set_attribute("style", "display: block");
    }
    Browser.set_marker("error", message);
}

/// Starts the app on the canvas `#sphere_lab_canvas`, with the URL fragment as its link.
pub fn start() {
    eframe::WebLogger::init(log::LevelFilter::Warn).ok();
    wasm_bindgen_futures::spawn_local(async {
        let Some(doc) = document() else { return };
        let canvas = doc
            .get_element_by_id("sphere_lab_canvas")
            .and_then(|c| c.dyn_into::<web_sys::HtmlCanvasElement>().ok());
        let Some(canvas) = canvas else {
            show_page_error("Sphere Lab cannot start: the page has no canvas.");
            return;
        };
        let hash = web_sys::window()
            .and_then(|w| w.location().hash().ok())
            .unwrap_or_default();
        let options = AppOptions {
            link: (!hash.is_empty()).then_some(hash),
            ..AppOptions::default()
        };
        let result = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| Ok(Box::new(SphereLabApp::new(cc, Box::new(Browser), options)))),
            )
            .await;
        match result {
            Ok(()) => {
                if let Some(el) = doc.get_element_by_id("loading") {
                    el.remove();
                }
            }
            Err(e) => show_page_error(&format!(
                "Sphere Lab cannot start: {e:?}. It needs WebGL2 or WebGPU; try a current browser with hardware acceleration on."
            )),
        }
    });
}

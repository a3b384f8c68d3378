//! What differs between the browser and the desktop, behind one small trait.

/// Services the app needs from where it runs.
pub trait Platform {
    /// Offers `bytes` to the user as a file called `name`; says where it went.
    fn save_file(&self, name: &str, mime: &str, bytes: &[u8]) -> Result<String, String>;
    /// The address a share link's fragment is appended to.
    fn link_base(&self) -> String;
    /// Publishes a value for automated tests (the web page's `document.body.dataset`).
    fn set_marker(&self, _key: &str, _value: &str) {}
    /// Worker threads for background jobs; 0 runs them in slices on the frame loop.
    fn worker_threads(&self) -> usize {
        0
    }
}

/// The desktop: files go to the working directory, written like the command line's outputs
/// ([`crate::files::write_atomically`]: never over something that is not a plain file, never
/// half a file).
#[cfg(not(target_arch = "wasm32"))]
#[derive(Clone, Copy, Debug, Default)]
pub struct Desktop;

#[cfg(not(target_arch = "wasm32"))]
impl Platform for Desktop {
    fn save_file(&self, name: &str, _mime: &str, bytes: &[u8]) -> Result<String, String> {
        let path = std::env::current_dir()
            .map_err(|e| format!("no working directory: {e}"))?
            .join(name);
        crate::files::write_atomically(&path, |w| Ok(w.write_all(bytes)?))
            .map_err(|e| format!("{e:#}"))?;
        Ok(format!("saved {}", path.display()))
    }

    fn link_base(&self) -> String {
        // Append to the web app's address, or pass to `sphere-lab --link`.
        String::new()
    }

    fn worker_threads(&self) -> usize {
        std::thread::available_parallelism().map_or(1, usize::from)
    }
}

//! What the app shares with the world outside it: share links and saved state, embeds in a
//! host page, downloads (screenshots, the compared runs' CSV) and clips of the history.

pub mod clips;
pub(super) mod downloads;
pub mod embed;
pub mod link;
pub mod video;

//! Baxter left arm (Fig. 5). Placeholder, filled below.
pub mod dynamics;
pub mod params;
pub mod spatial;

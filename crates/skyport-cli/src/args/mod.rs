//! The option groups that several commands flatten into theirs (`#[command(flatten)]`), so
//! that every command reads the same scenes and spells an option the same way:
//! [`scene::SceneArgs`] (which scene, in any format, and what to change in it) and
//! [`sampling::SamplingArgs`] (how the dome is sampled).

pub mod sampling;
pub mod scene;

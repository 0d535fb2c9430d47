//! One module per subcommand: each holds its options (`...Args`) and its `run`.

pub mod bench;
pub mod compare;
pub mod demo;
pub mod merge;
pub mod portals;
pub mod reference;
pub mod render;

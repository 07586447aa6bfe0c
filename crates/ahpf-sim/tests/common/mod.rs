//! Helpers shared by the integration tests (`mod common;`).

pub mod reference_plant;

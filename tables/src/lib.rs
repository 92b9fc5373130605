//! `ctr-tables`: the result tables every stage writes — the simulation study's waypoints and
//! paths, the bag replay's steps, the report's reduction and per-run tables — through one
//! writer ([`Table`]: the same columns as Parquet, CSV and Markdown), and the statistics their
//! summaries use ([`stats`]: mean, standard deviation, median).

pub mod stats;
mod table;

pub use table::{Table, TableError, Values};

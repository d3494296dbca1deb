//! The `rotorsim` command line: arguments and subcommands (thin over the library).

pub mod args;
pub mod commands;
pub mod px4;
pub mod signals;

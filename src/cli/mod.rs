//! The `rotorsim` command line: arguments and subcommands (thin over the library).

pub mod args;
pub mod commands;
pub mod signals;

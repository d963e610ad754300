//! arm-codegen's integration tests, one binary (each file a module): the CLI (it runs the
//! `armgen` binary, so the binary needs the `cli` feature), lowering, the report and tuning.

mod cli;
mod corpus;
mod identify_cli;
mod lowering;
mod paper_report;
mod report_generic;
mod report_plots;
mod report_verdict;
mod robustness;
mod scaffold;
mod tune;
mod workflow;

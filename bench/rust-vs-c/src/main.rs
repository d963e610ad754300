//! Times the emitted Rust and the emitted C of the UR5 and the Panda, function by function,
//! in one process: the same inputs (black-boxed), rounds alternating between the two, the
//! median ns per call of each and the median of the rounds' ratios Rust / C.
//!
//! `cargo run --release` (bench/run_all.sh rust-vs-c pins it to one CPU with taskset and
//! writes bench/results/rust-vs-c.md). Prints a Markdown table.

use std::hint::black_box;
use std::time::Instant;

/// The inputs of every function: q, q̇, q̈, τ (the first N entries of each are used).
pub struct State {
    q: [f64; 8],
    qd: [f64; 8],
    qdd: [f64; 8],
    tau: [f64; 8],
}

macro_rules! entries {
    ($($name:ident),*) => {
        impl State {
            $(
                fn $name<const N: usize>(&self) -> &[f64; N] {
                    self.$name[..N].try_into().expect("at most 8 joints")
                }
            )*
        }
    };
}
entries!(q, qd, qdd, tau);

/// One function of one model, in Rust and in C.
pub struct Function {
    model: &'static str,
    name: &'static str,
    ops: usize,
    rust: fn(&State),
    c: fn(&State),
}

include!(concat!(env!("OUT_DIR"), "/items.rs"));

/// ns per call of `f` over `calls` calls.
fn time(f: fn(&State), s: &State, calls: usize) -> f64 {
    let start = Instant::now();
    for _ in 0..calls {
        f(black_box(s));
    }
    start.elapsed().as_nanos() as f64 / calls as f64
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let s = State {
        q: [0.3, -0.7, 1.1, -0.4, 0.9, -1.3, 0.5, 0.0],
        qd: [0.5, -0.2, 0.8, 1.0, -0.6, 0.3, -0.9, 0.0],
        qdd: [1.0, -0.5, 0.2, 0.7, -1.2, 0.4, 0.6, 0.0],
        tau: [2.0, -1.0, 0.5, 1.5, -0.8, 0.3, -0.2, 0.0],
    };
    const ROUNDS: usize = 31;
    println!("| model | function | ops | Rust (ns) | C (ns) | Rust / C |");
    println!("|---|---|---:|---:|---:|---:|");
    for f in FUNCTIONS {
        // About 2 ms per round and side.
        let once = time(f.c, &s, 100).max(1.0);
        let calls = ((2e6 / once) as usize).clamp(10, 1_000_000);
        let (mut rust, mut c, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
        for r in 0..ROUNDS {
            // Alternate which goes first.
            let (a, b) = if r % 2 == 0 {
                let a = time(f.rust, &s, calls);
                (a, time(f.c, &s, calls))
            } else {
                let b = time(f.c, &s, calls);
                (time(f.rust, &s, calls), b)
            };
            rust.push(a);
            c.push(b);
            ratio.push(a / b);
        }
        println!(
            "| {} | `{}` | {} | {:.1} | {:.1} | {:.2} |",
            f.model,
            f.name,
            f.ops,
            median(&mut rust),
            median(&mut c),
            median(&mut ratio)
        );
    }
}

//! The table of every generated function of a model — its Rust and C signatures and what it
//! computes, with units — read back from the emitters' own output, so it cannot disagree with
//! the code (`armgen emit MODEL --list` prints it; README.md holds the paper arm's, and
//! `tests/tests/readme.rs` checks that it is current).

use std::fmt::Write as _;

use syn::{ImplItem, Item};

use super::c::{self, COptions};
use super::rust::{self, RustOptions};
use super::Precision;
use crate::Analysis;

/// A Rust item as one line: attributes and body dropped, whitespace collapsed.
fn one_line(text: &str) -> String {
    let joined = text.split_whitespace().collect::<Vec<_>>().join(" ");
    joined
        .replace("( ", "(")
        .replace(", )", ")")
        .trim_end_matches(" {}")
        .trim_end_matches(';')
        .trim_start_matches("pub ")
        .to_string()
}

fn rust_signature(sig: &syn::Signature) -> String {
    let item: syn::ItemFn = syn::parse_quote!(#sig {});
    one_line(&prettyplease::unparse(&syn::File {
        shebang: None,
        attrs: Vec::new(),
        items: vec![Item::Fn(item)],
    }))
}

/// The first sentence of a doc text (up to ". " or the end).
fn first_sentence(doc: &str) -> String {
    let doc = doc.trim();
    match doc.find(". ") {
        Some(at) => doc[..=at].to_string(),
        None => doc.to_string(),
    }
}

/// (name, signature, doc) of every `static inline` function of a C header, in order.
fn c_functions(header: &str, prefix: &str) -> Vec<(String, String, String)> {
    let mut out = Vec::new();
    let mut doc = String::new();
    for line in header.lines() {
        if let Some(text) = line.strip_prefix("/** ") {
            doc = text.trim_end_matches("*/").trim().to_string();
        } else if let Some(sig) = line.strip_prefix("static inline ") {
            let sig = sig.trim_end_matches('{').trim().to_string();
            let name = sig
                .split('(')
                .next()
                .and_then(|s| s.split_whitespace().last())
                .unwrap_or("")
                .trim_start_matches('*');
            let short = name
                .strip_prefix(&format!("{prefix}_"))
                .unwrap_or(name)
                .to_string();
            out.push((short, sig, std::mem::take(&mut doc)));
        } else if !line.starts_with(' ') && !line.is_empty() {
            doc.clear();
        }
    }
    out
}

/// The Rust counterpart of a C function that is not a generated Rust function: the
/// controller's tables are constants in Rust, and the cached reference is a method.
fn rust_counterpart(c_name: &str) -> Option<&'static str> {
    Some(match c_name {
        "gain" => "const K",
        "q_star" => "const Q_STAR",
        "u_star" => "const U_STAR",
        "gain_table" => "const GAIN_TABLE",
        "gain_table_q" => "const GAIN_TABLE_Q",
        "control_reference" => "Reference::control",
        _ => return None,
    })
}

/// The generated Rust's functions and methods, `(name, signature)`, and its constants,
/// `(name, "const NAME: type")`, read back from the Rust emitter's items.
type RustItems = (Vec<(String, String)>, Vec<(String, String)>);

/// The Rust items of the model's module (rendered even when a constant is out of range:
/// the table shows signatures and docs).
fn rust_items(analysis: &Analysis) -> RustItems {
    let file: Option<syn::File> =
        syn::parse2(rust::render(analysis, &RustOptions::default()).0).ok();
    let mut rust_fns: Vec<(String, String)> = Vec::new();
    let mut consts: Vec<(String, String)> = Vec::new();
    for item in file.map(|f| f.items).unwrap_or_default() {
        match item {
            // The public functions (not the private `sincos` kernel they call).
            Item::Fn(f) if matches!(f.vis, syn::Visibility::Public(_)) => {
                rust_fns.push((f.sig.ident.to_string(), rust_signature(&f.sig)))
            }
            Item::Const(k) => {
                let ty = &k.ty;
                consts.push((
                    k.ident.to_string(),
                    one_line(&format!("const {}: {}", k.ident, quote::quote!(#ty))),
                ));
            }
            Item::Impl(i) if i.trait_.is_none() => {
                let owner = match &*i.self_ty {
                    syn::Type::Path(p) => p
                        .path
                        .segments
                        .last()
                        .map(|s| s.ident.to_string())
                        .unwrap_or_default(),
                    _ => String::new(),
                };
                for m in i.items {
                    if let ImplItem::Fn(m) = m {
                        rust_fns.push((
                            format!("{owner}::{}", m.sig.ident),
                            rust_signature(&m.sig).replacen("fn ", &format!("fn {owner}::"), 1),
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    (rust_fns, consts)
}

/// The Rust signature of the C function `name`: the function of the same name, or its
/// [`rust_counterpart`].
fn rust_signature_of(name: &str, (rust_fns, consts): &RustItems) -> Option<String> {
    let tidy = |s: &str| s.replace(" ;", ";");
    match rust_counterpart(name) {
        Some(konst) if konst.starts_with("const ") => consts
            .iter()
            .find(|(n, _)| n == &konst["const ".len()..])
            .map(|(_, sig)| tidy(sig)),
        Some(method) => rust_fns
            .iter()
            .find(|(n, _)| n == method)
            .map(|(_, sig)| sig.clone()),
        None => rust_fns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, sig)| sig.clone()),
    }
}

/// The markdown table of every generated function of the model: Rust (f64) and C (float)
/// signatures, and the first sentence of its documentation (what it computes, units).
pub fn function_table(analysis: &Analysis) -> String {
    let rust = rust_items(analysis);
    let header = c::render(
        analysis,
        &COptions {
            precision: Precision::F32,
        },
        None,
    )
    .0;
    // One table row per function: user text in the docs (weight names) stays on its line.
    let cell = |s: &str| super::comment_text(s).replace('|', "\\|");
    let mut out = String::from(
        "| function | Rust (`f64`) | C (`float`) | computes |\n| --- | --- | --- | --- |\n",
    );
    let c_fns = c_functions(&header, &analysis.model.name);
    for (name, c_sig, c_doc) in &c_fns {
        // A program's documentation, else the header's one-line comment.
        let doc = analysis
            .functions
            .programs
            .iter()
            .find(|p| &p.name == name)
            .map_or(c_doc.clone(), |p| p.doc.clone());
        let rust = rust_signature_of(name, &rust)
            .map_or_else(|| "—".to_string(), |s| format!("`{}`", cell(&s)));
        let _ = writeln!(
            out,
            "| `{name}` | {rust} | `{}` | {} |",
            cell(c_sig),
            cell(&first_sentence(&doc))
        );
    }
    // Generated Rust functions without a C counterpart (none today), so none goes unlisted.
    for (name, sig) in &rust.0 {
        let known = c_fns
            .iter()
            .any(|(n, _, _)| n == name || rust_counterpart(n) == Some(name.as_str()));
        if !known && !name.ends_with("::code") {
            let _ = writeln!(out, "| `{name}` | `{}` | — | |", cell(sig));
        }
    }
    out
}

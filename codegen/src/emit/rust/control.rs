//! The controller in generated Rust: the gain, operating point and sample period as
//! constants, the gain table, and for the feedforward law the cached `Reference` type
//! (`set_reference`, `Reference::control`).

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use super::Printer;
use crate::control::design::Law;
use crate::control::emitted::ControlConstants;
use crate::emit::comment_text;

impl Printer {
    /// The controller's items: `K`, `Q_STAR`, `U_STAR`, `SAMPLE_PERIOD`, the gain table when
    /// it has entries, and the cached reference for the feedforward law.
    pub(super) fn control_items(&self, c: &ControlConstants, n: usize) -> TokenStream {
        let real = self.real();
        let (rows, cols) = (
            Literal::usize_unsuffixed(n),
            Literal::usize_unsuffixed(2 * n),
        );
        self.range.at("constant `K`");
        let k = self.matrix(&c.gain);
        let q_star = self.constant_literals("Q_STAR", c.q_star.iter().copied());
        let u_star = self.constant_literals("U_STAR", c.u_star.iter().copied());
        self.range.at("constant `SAMPLE_PERIOD`");
        let period = self.literal(c.period);
        let k_doc = comment_text(&format!(" LQR gain K (N×2N, N·m per rad and per rad/s): discrete-time, weights `{}`, T = {} s, at q* ({}).", c.weights, c.period, c.law.label()));
        let table = self.gain_table(c, n);
        let reference = (c.law == Law::Feedforward).then(|| self.reference(n));
        quote! {
            #[doc = #k_doc]
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const K: [[#real; #cols]; #rows] = #k;
            /// The operating point q* of the design (rad); q̇* = 0.
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const Q_STAR: [#real; #rows] = [#(#q_star),*];
            /// The holding input u* = G(q*) (N·m).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const U_STAR: [#real; #rows] = [#(#u_star),*];
            /// The control period the gains are designed for (s).
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const SAMPLE_PERIOD: #real = #period;
            #table
            #reference
        }
    }

    /// `GAIN_TABLE_NAMES`, `GAIN_TABLE_Q` and `GAIN_TABLE`; nothing for an empty table.
    fn gain_table(&self, c: &ControlConstants, n: usize) -> Option<TokenStream> {
        let real = self.real();
        let (rows, cols) = (
            Literal::usize_unsuffixed(n),
            Literal::usize_unsuffixed(2 * n),
        );
        let entries = Literal::usize_unsuffixed(c.table.len());
        self.range.at("constant `GAIN_TABLE_Q`");
        let table_q: Vec<TokenStream> = c
            .table
            .iter()
            .map(|(_, q, _)| {
                let v: Vec<TokenStream> = q.iter().map(|&x| self.literal(x)).collect();
                quote!([#(#v),*])
            })
            .collect();
        self.range.at("constant `GAIN_TABLE`");
        let table_k: Vec<TokenStream> = c.table.iter().map(|(_, _, k)| self.matrix(k)).collect();
        let table_names: Vec<&str> = c.table.iter().map(|(name, _, _)| name.as_str()).collect();
        let table_doc = comment_text(&format!(" Gain table for gain scheduling: the gain designed at each waypoint's joint target (weights `{}`), same order as `GAIN_TABLE_Q`.", c.table_weights));
        (!c.table.is_empty()).then(|| quote! {
            /// Waypoint names of the gain table.
            pub const GAIN_TABLE_NAMES: [&str; #entries] = [#(#table_names),*];
            /// Joint targets (rad) of the gain table's operating points.
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const GAIN_TABLE_Q: [[#real; #rows]; #entries] = [#(#table_q),*];
            #[doc = #table_doc]
            #[allow(clippy::approx_constant, clippy::excessive_precision, clippy::unreadable_literal)]
            pub const GAIN_TABLE: [[[#real; #cols]; #rows]; #entries] = [#(#table_k),*];
        })
    }

    /// The feedforward law's `Reference`, `set_reference` and `Reference::control`.
    fn reference(&self, n: usize) -> TokenStream {
        let real = self.real();
        let (rows, cols) = (
            Literal::usize_unsuffixed(n),
            Literal::usize_unsuffixed(2 * n),
        );
        quote! {
            /// A reference with its feedforward G(q_ref) cached: make one per reference with
            /// [`set_reference`], then call [`Reference::control`] every tick (no trigonometry).
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Reference {
                /// x_ref = [q_ref; q̇_ref].
                pub x_ref: [#real; #cols],
                /// G(q_ref) (N·m).
                pub g_ref: [#real; #rows],
            }

            /// Caches the feedforward of a reference (the only trigonometry of the controller).
            #[inline]
            pub fn set_reference(x_ref: &[#real; #cols]) -> Reference {
                Reference { x_ref: *x_ref, g_ref: control_feedforward(x_ref) }
            }

            impl Reference {
                /// One control tick: u = G(q_ref) − K (x − x_ref) (N·m) for the measured x.
                #[inline]
                pub fn control(&self, x: &[#real; #cols]) -> [#real; #rows] {
                    control_tick(x, &self.x_ref, &self.g_ref)
                }
            }
        }
    }
}

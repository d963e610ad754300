//! The standard function set of a model, lowered: what every emitter prints. Every dynamics
//! function is lowered from each derived form (the specs are in `specs.rs`), the cheaper
//! program kept and the choice recorded; [`lower_functions`] lowers functions beyond the set.

use super::lower::{factor_and_lower, FunctionSpec};
use super::optimize::Factorizer;
use super::specs::{dynamics_specs, inverse_kinematics};
use super::OpCounts;
use super::Program;
use crate::expr::ExprPool;
use crate::mechanics::{Derivation, Dynamics, Form};
use crate::model::Model;

/// Every lowered function of a model, in a fixed order.
#[derive(Clone, Debug)]
pub struct FunctionSet {
    /// Degrees of freedom.
    pub dof: usize,
    /// The functions, in emission order.
    pub programs: Vec<Program>,
    /// For each dynamics function, the forms it was lowered from and the one kept.
    pub choices: Vec<FormChoiceRecord>,
}

/// How one function's form was chosen.
#[derive(Clone, Debug)]
pub struct FormChoiceRecord {
    /// The function.
    pub function: String,
    /// Each form it was lowered from, with its operation counts.
    pub candidates: Vec<(Form, OpCounts)>,
    /// The form emitted: the lowest [`OpCounts::cost`], the Lagrangian form on a tie.
    pub chosen: Form,
    /// Where a form has several ways to compute the function (forward dynamics by LDLᵀ or
    /// by articulated bodies, the linearisation's M⁻¹ by solves or symmetric): each way
    /// with its counts; the cheapest of a form is that form's candidate.
    pub variants: Vec<(Form, String, OpCounts)>,
}

impl FunctionSet {
    /// The function with a name, if the model has it (every model has the dynamics
    /// functions; `inverse_kinematics` and the controller's only when declared).
    pub fn get(&self, name: &str) -> Option<&Program> {
        self.programs.iter().find(|p| p.name == name)
    }

    /// A listing of every program (deterministic).
    pub fn to_text(&self) -> String {
        self.programs
            .iter()
            .map(Program::to_text)
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// One lowering of a function on its way to being emitted: whether it has had the final
/// pass ([`super::lower::refine`]) and which entry of the variant list records it.
struct Lowered {
    program: Program,
    refined: bool,
    variant: Option<usize>,
}

/// Variants of one function within a form: function name, form, label, op counts.
type Variants = Vec<(String, Form, String, OpCounts)>;

impl Lowered {
    fn new(program: Program) -> Self {
        Lowered {
            program,
            refined: false,
            variant: None,
        }
    }

    fn cost(&self) -> usize {
        self.program.op_counts().cost()
    }

    /// The final pass, once; the variant's record follows the new counts.
    fn refine(&mut self, variants: &mut Variants) {
        if self.refined {
            return;
        }
        super::lower::refine(&mut self.program);
        self.refined = true;
        if let Some(i) = self.variant {
            variants[i].3 = self.program.op_counts();
        }
    }
}

/// Two lowerings of one function whose costs are within 5 % of each other get the final
/// pass before they are compared, so the pass cannot reverse the choice; others keep their
/// counts (the pass saves a few per cent at most) and only the one chosen gets it.
fn refine_if_close(a: &mut Lowered, b: &mut Lowered, variants: &mut Variants) {
    let (ca, cb) = (a.cost(), b.cost());
    if ca.max(cb) * 100 <= ca.min(cb) * 105 {
        a.refine(variants);
        b.refine(variants);
    }
}

/// Lowers the standard functions of a derived model: every dynamics function from each
/// derived form, keeping per function the cheaper program under [`OpCounts::cost`].
pub fn build_functions(model: &Model, derivation: &mut Derivation) -> FunctionSet {
    let n = model.dof();
    let forms: Vec<Dynamics> = derivation.forms().cloned().collect();
    let pool = &mut derivation.pool;
    let mut factorizer = Factorizer::new();
    let mut variants: Variants = Vec::new();
    let lowered: Vec<(Form, Vec<Lowered>)> = forms
        .iter()
        .map(|dy| {
            let programs = lower_form(pool, &mut factorizer, model, dy, &mut variants);
            (dy.form, programs)
        })
        .collect();
    let (mut programs, mut choices) = choose_forms(lowered, &mut variants);
    if let Some(at) = programs.iter().position(|p| p.name == "linearize") {
        programs.insert(at + 1, super::lower::aba_derivatives(&programs[at]));
        if let Some(c) = choices.iter().position(|c| c.function == "linearize") {
            let mut record = choices[c].clone();
            record.function = "aba_derivatives".into();
            choices.insert(c + 1, record);
        }
    }
    // Inverse kinematics does not depend on the form; it goes before forward kinematics.
    let fk_at = programs
        .iter()
        .position(|p| p.name == "forward_kinematics")
        .unwrap_or(programs.len());
    let mut specs = Vec::new();
    if let (Some(_), Ok(g)) = (&model.ik, model.yaw_pitch_pitch()) {
        specs.push(inverse_kinematics(pool, &g));
    }
    for (offset, s) in specs.into_iter().enumerate() {
        let mut p = factor_and_lower(pool, &mut factorizer, s);
        super::lower::refine(&mut p);
        programs.insert(fk_at + offset, p);
    }
    FunctionSet {
        dof: n,
        programs,
        choices,
    }
}

/// The dynamics functions of one form, lowered, one per function: of several variants
/// (which follow each other) the cheapest, the first on a tie. Each variant is recorded in
/// `variants`.
fn lower_form(
    pool: &mut ExprPool,
    factorizer: &mut Factorizer,
    model: &Model,
    dy: &Dynamics,
    variants: &mut Variants,
) -> Vec<Lowered> {
    let specs = dynamics_specs(model, pool, dy);
    let mut programs: Vec<Lowered> = Vec::new();
    for s in specs {
        let label = s.variant.clone();
        let mut l = lower_spec(pool, factorizer, dy.form, model.dof(), s, variants);
        if !label.is_empty() {
            l.variant = Some(variants.len());
            variants.push((
                l.program.name.clone(),
                dy.form,
                label,
                l.program.op_counts(),
            ));
        }
        match programs.last_mut() {
            Some(last) if last.program.name == l.program.name => {
                if l.cost() < last.cost() {
                    *last = l;
                }
            }
            _ => programs.push(l),
        }
    }
    programs
}

/// One function of a form, lowered. Horner factoring pays on the expanded form; on the
/// recursive DAG it can cost more than it saves, so there both are lowered (up to 12
/// joints: beyond, the programs are large and the factored lowering alone is kept) and the
/// cheaper wins.
fn lower_spec(
    pool: &mut ExprPool,
    factorizer: &mut Factorizer,
    form: Form,
    n: usize,
    s: FunctionSpec,
    variants: &mut Variants,
) -> Lowered {
    if form == Form::Recursive && n <= 12 {
        let mut plain = Lowered::new(super::lower::lower(pool, s.clone()));
        let mut factored = Lowered::new(factor_and_lower(pool, factorizer, s));
        refine_if_close(&mut plain, &mut factored, variants);
        if plain.cost() < factored.cost() {
            plain
        } else {
            factored
        }
    } else {
        Lowered::new(factor_and_lower(pool, factorizer, s))
    }
}

/// Per function, the cheapest form's program (the first form on a tie), with the final
/// pass, and the record of the choice.
fn choose_forms(
    lowered: Vec<(Form, Vec<Lowered>)>,
    variants: &mut Variants,
) -> (Vec<Program>, Vec<FormChoiceRecord>) {
    let mut per_form: Vec<(Form, std::vec::IntoIter<Lowered>)> = lowered
        .into_iter()
        .map(|(form, programs)| (form, programs.into_iter()))
        .collect();
    let count = per_form.first().map_or(0, |f| f.1.len());
    let mut programs = Vec::with_capacity(count + 1);
    let mut choices = Vec::with_capacity(count);
    for _ in 0..count {
        // The same function from each form, in form order.
        let mut cands: Vec<(Form, Lowered)> = per_form
            .iter_mut()
            .map(|(form, it)| (*form, it.next().expect("every form has every function")))
            .collect();
        debug_assert!(cands
            .iter()
            .all(|c| c.1.program.name == cands[0].1.program.name));
        if let [(_, a), (_, b)] = &mut cands[..] {
            refine_if_close(a, b, variants);
        }
        // The cheapest (the first form on a tie) gets the final pass, and the record shows
        // what is emitted.
        let at = (0..cands.len())
            .min_by_key(|&i| cands[i].1.cost())
            .expect("at least one form");
        cands[at].1.refine(variants);
        let candidates: Vec<(Form, OpCounts)> = cands
            .iter()
            .map(|(form, l)| (*form, l.program.op_counts()))
            .collect();
        let (chosen, best) = cands.swap_remove(at);
        let name = best.program.name.clone();
        choices.push(FormChoiceRecord {
            variants: variants
                .iter()
                .filter(|v| v.0 == name)
                .map(|v| (v.1, v.2.clone(), v.3))
                .collect(),
            function: name,
            candidates,
            chosen,
        });
        programs.push(best.program);
    }
    (programs, choices)
}

/// Lowers functions beyond the standard set (the controller's, say) over a derivation's
/// pool: one Horner factorisation shared by all of `specs`, then the final pass
/// ([`super::refine`]) on each program, in the order given. The caller appends the programs
/// to its [`FunctionSet`].
pub fn lower_functions(derivation: &mut Derivation, specs: &[FunctionSpec]) -> Vec<Program> {
    let pool = &mut derivation.pool;
    let mut factorizer = Factorizer::new();
    specs
        .iter()
        .map(|s| {
            let mut p = factor_and_lower(pool, &mut factorizer, s.clone());
            super::lower::refine(&mut p);
            p
        })
        .collect()
}

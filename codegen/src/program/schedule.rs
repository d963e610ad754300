//! The order of a program's statements: depth first from what the function needs, so that a
//! value is computed shortly before its users and few values are live at a time.
//!
//! Lowering numbers ops in the order it meets expression nodes, which for a big function
//! (the Panda's `linearize`, 7 932 ops) computes many values long before their users: the C
//! compiler, which keeps the statement order (gcc has no register-pressure scheduling before
//! register allocation on x86-64), then spills them. Emitting every value just before its
//! first user, the larger operand subtree first (Sethi–Ullman), measured 1 600 → 1 150 ns for
//! that function (`bench/peers/run_urdf.sh`, 2026-12-16). The ops are the same and each
//! computes what it computed, so the results are bit for bit those of the old order.

use super::{Program, Temp};

/// Reorders `program`'s ops: the guards' values first, in the guards' order (so a failing
/// guard is found before anything else is computed, as before), then each output entry's, in
/// output order; each op's operands before it, the one with the larger expression tree first.
/// Guards stay sorted by temporary, each right after its value.
pub fn schedule(program: &mut Program) {
    let n = program.ops.len();
    // Tree size of each op with shared subtrees counted at each use (saturating): a cheap
    // stand-in for the registers its evaluation needs.
    let mut size = vec![0u64; n];
    for (i, op) in program.ops.iter().enumerate() {
        let mut s = 1u64;
        op.for_each_operand(|t| s = s.saturating_add(size[t.0 as usize]));
        size[i] = s;
    }
    let roots: Vec<Temp> = program
        .guards
        .iter()
        .map(|g| g.value)
        .chain(
            program
                .outputs
                .iter()
                .flat_map(|o| o.values.iter().copied()),
        )
        .collect();
    let mut new_index = vec![u32::MAX; n];
    let mut order: Vec<usize> = Vec::with_capacity(n);
    // Iterative post-order: (op, whether its operands are pushed).
    let mut stack: Vec<(usize, bool)> = Vec::new();
    for root in roots {
        stack.push((root.0 as usize, false));
        while let Some((i, expanded)) = stack.pop() {
            if new_index[i] != u32::MAX {
                continue;
            }
            if expanded {
                new_index[i] = order.len() as u32;
                order.push(i);
                continue;
            }
            stack.push((i, true));
            let mut operands: Vec<usize> = Vec::new();
            program.ops[i].for_each_operand(|t| {
                let t = t.0 as usize;
                if new_index[t] == u32::MAX && !operands.contains(&t) {
                    operands.push(t);
                }
            });
            // The larger first (on a tie the earlier operand): it is pushed last.
            operands.sort_by(|a, b| size[*b].cmp(&size[*a]));
            stack.extend(operands.into_iter().rev().map(|t| (t, false)));
        }
    }
    if order.iter().enumerate().all(|(k, &i)| k == i) && order.len() == n {
        return;
    }
    let new_index: Vec<Temp> = new_index.into_iter().map(Temp).collect();
    let ops = order
        .iter()
        .map(|&i| program.ops[i].map_operands(|t| new_index[t.0 as usize]))
        .collect();
    program.renumber(ops, &new_index);
    // A guard whose value another guard's value needs was before it already (operands come
    // first in any order), so this keeps the order guards are checked in.
    program.guards.sort_by_key(|g| g.value);
}

//! Goldfarb-Idnani QP on its own: textbook examples, degeneracy, infeasibility, errors, and a
//! cross-check against clarabel (interior point) on random strictly convex QPs.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sqp::Error;
use sqp::qp::{self, QpSolver};

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

/// KKT residual of a QP solution computed from the data alone (independent of the solver):
/// max of stationarity |Gx + a - Ceq'l - Cin'u|_inf, primal violation, dual violation and
/// complementarity |u_i (Cin x - b)_i|.
fn kkt(
    g: &[f64],
    a: &[f64],
    ceq: &[f64],
    beq: &[f64],
    cin: &[f64],
    bin: &[f64],
    s: &qp::QpSolution,
) -> f64 {
    let n = a.len();
    let mut res = 0.0f64;
    for i in 0..n {
        let mut v = a[i];
        for j in 0..n {
            v += g[i * n + j] * s.x[j];
        }
        for (k, l) in s.lambda_eq.iter().enumerate() {
            v -= ceq[k * n + i] * l;
        }
        for (k, l) in s.lambda_ineq.iter().enumerate() {
            v -= cin[k * n + i] * l;
        }
        res = res.max(v.abs());
    }
    for (k, b) in beq.iter().enumerate() {
        let r: f64 = (0..n).map(|j| ceq[k * n + j] * s.x[j]).sum::<f64>() - b;
        res = res.max(r.abs());
    }
    for (k, b) in bin.iter().enumerate() {
        let r: f64 = (0..n).map(|j| cin[k * n + j] * s.x[j]).sum::<f64>() - b;
        res = res
            .max((-r).max(0.0))
            .max((-s.lambda_ineq[k]).max(0.0))
            .max((s.lambda_ineq[k] * r).abs());
    }
    res
}

/// Nocedal & Wright, Numerical Optimization (2nd ed.), Example 16.2: equality-constrained QP
/// with solution x* = (2, -1, 1), lambda* = (3, -2).
#[test]
fn nocedal_wright_example_16_2() {
    let g = [6.0, 2.0, 1.0, 2.0, 5.0, 2.0, 1.0, 2.0, 4.0];
    let a = [-8.0, -3.0, -3.0];
    let ceq = [1.0, 0.0, 1.0, 0.0, 1.0, 1.0];
    let beq = [3.0, 0.0];
    let s = qp::solve(&g, &a, &ceq, &beq, &[], &[]).unwrap();
    // 1e-12: a 3x3 well-conditioned system, rounding only.
    assert!(close(&s.x, &[2.0, -1.0, 1.0], 1e-12), "{:?}", s.x);
    assert!(
        close(&s.lambda_eq, &[3.0, -2.0], 1e-12),
        "{:?}",
        s.lambda_eq
    );
    // f = 1/2 x'Gx + a'x at (2,-1,1): 3*4 - 4 + 2 + 2.5 - 2 + 2 - 16 + 3 - 3 = -3.5
    assert!((s.obj + 3.5).abs() < 1e-12, "{}", s.obj);
}

/// Nocedal & Wright, Example 16.4: min (x1-1)^2 + (x2-2.5)^2 over a pentagon; solution
/// x* = (1.4, 1.7) with only the first constraint active, multiplier 0.8.
#[test]
fn nocedal_wright_example_16_4() {
    let g = [2.0, 0.0, 0.0, 2.0];
    let a = [-2.0, -5.0];
    let cin = [1.0, -2.0, -1.0, -2.0, -1.0, 2.0, 1.0, 0.0, 0.0, 1.0];
    let bin = [-2.0, -6.0, -2.0, 0.0, 0.0];
    let s = qp::solve(&g, &a, &[], &[], &cin, &bin).unwrap();
    assert!(close(&s.x, &[1.4, 1.7], 1e-12), "{:?}", s.x);
    assert!(
        close(&s.lambda_ineq, &[0.8, 0.0, 0.0, 0.0, 0.0], 1e-12),
        "{:?}",
        s.lambda_ineq
    );
    assert_eq!(s.active, vec![0]);
    // objective without the constant 1 + 6.25: 0.16 + 0.64 - 7.25
    assert!((s.obj - (0.16 + 0.64 - 7.25)).abs() < 1e-12);
}

/// The example of R's quadprog::solve.QP documentation: D = I, d = (0,5,0),
/// A = [[-4,2,0],[-3,1,-2],[0,0,1]] (constraints are the columns), b0 = (-8,2,0);
/// documented solution (0.4761905, 1.0476190, 2.0952381), value -2.380952 (= -50/21).
#[test]
fn quadprog_documentation_example() {
    let g = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let a = [0.0, -5.0, 0.0];
    let cin = [-4.0, -3.0, 0.0, 2.0, 1.0, 0.0, 0.0, -2.0, 1.0];
    let bin = [-8.0, 2.0, 0.0];
    let s = qp::solve(&g, &a, &[], &[], &cin, &bin).unwrap();
    // exact solution (10/21, 22/21, 44/21)
    assert!(
        close(&s.x, &[10.0 / 21.0, 22.0 / 21.0, 44.0 / 21.0], 1e-12),
        "{:?}",
        s.x
    );
    assert!((s.obj + 50.0 / 21.0).abs() < 1e-12, "{}", s.obj);
}

/// Degenerate active set: each constraint of Example 16.4 repeated three times, one of the
/// copies scaled by 2, plus a redundant equality pair. The solution must not change and the
/// multipliers must still satisfy KKT.
#[test]
fn degenerate_duplicate_constraints() {
    let g = [2.0, 0.0, 0.0, 2.0];
    let a = [-2.0, -5.0];
    let base = [
        [1.0, -2.0, -2.0],
        [-1.0, -2.0, -6.0],
        [-1.0, 2.0, -2.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    let mut cin = Vec::new();
    let mut bin = Vec::new();
    for scale in [1.0, 2.0, 1.0] {
        for r in &base {
            cin.extend([scale * r[0], scale * r[1]]);
            bin.push(scale * r[2]);
        }
    }
    // x1 - 2 x2 = -2 (active at the solution anyway) stated twice.
    let ceq = [1.0, -2.0, 2.0, -4.0];
    let beq = [-2.0, -4.0];
    let s = qp::solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
    assert!(close(&s.x, &[1.4, 1.7], 1e-12), "{:?}", s.x);
    assert!(kkt(&g, &a, &ceq, &beq, &cin, &bin, &s) < 1e-12);
    let s = qp::solve(&g, &a, &[], &[], &cin, &bin).unwrap();
    assert!(close(&s.x, &[1.4, 1.7], 1e-12), "{:?}", s.x);
    assert!(kkt(&g, &a, &[], &[], &cin, &bin, &s) < 1e-12);
    // Total multiplier on the three copies of constraint 0: 0.8 (weighted by the scale).
    let total = s.lambda_ineq[0] + 2.0 * s.lambda_ineq[5] + s.lambda_ineq[10];
    assert!((total - 0.8).abs() < 1e-12, "{total}");
}

/// x1 >= 1 and x1 <= 0 cannot both hold.
#[test]
fn infeasible_qp_is_reported() {
    let g = [1.0, 0.0, 0.0, 1.0];
    let err = qp::solve(
        &g,
        &[0.0, 0.0],
        &[],
        &[],
        &[1.0, 0.0, -1.0, 0.0],
        &[1.0, 0.0],
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "qp: infeasible: inequality constraint 1 cannot be satisfied together with the active set"
    );
    // Inconsistent equalities: x1 + x2 = 1 and 2 x1 + 2 x2 = 3.
    let err = qp::solve(
        &g,
        &[0.0, 0.0],
        &[1.0, 1.0, 2.0, 2.0],
        &[1.0, 3.0],
        &[],
        &[],
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "qp: infeasible: equality constraint 1 cannot be satisfied together with the active set"
    );
    // An equality and inequalities in conflict: x1 = 2, x1 + x2 <= 1, x2 >= 0.
    let err = qp::solve(
        &g,
        &[0.0, 0.0],
        &[1.0, 0.0],
        &[2.0],
        &[-1.0, -1.0, 0.0, 1.0],
        &[-1.0, 0.0],
    )
    .unwrap_err();
    assert!(matches!(err, Error::QpInfeasible { .. }), "{err}");
}

#[test]
fn qp_input_errors() {
    let g = [1.0, 0.0, 0.0, 1.0];
    let e = qp::solve(&g[..3], &[0.0, 0.0], &[], &[], &[], &[]).unwrap_err();
    assert_eq!(e.to_string(), "qp: G has length 3, expected 4");
    let e = qp::solve(&g, &[0.0, 0.0], &[], &[], &[1.0], &[0.0]).unwrap_err();
    assert_eq!(e.to_string(), "qp: Cin has length 1, expected 2");
    let e = qp::solve(&g, &[0.0, f64::NAN], &[], &[], &[], &[]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "qp: a contains a non-finite value at index 1"
    );
    let e = qp::solve(&[1.0, 2.0, 2.0, 1.0], &[0.0, 0.0], &[], &[], &[], &[]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "qp: G is not positive definite (Cholesky pivot 1 = -3e0)"
    );
}

/// The workspace form gives the same answer as the one-shot form, across sizes.
#[test]
fn workspace_reuse_matches_one_shot() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut solver = QpSolver::new(1);
    for _ in 0..50 {
        let (g, a, ceq, beq, cin, bin) = random_qp(&mut rng);
        let one = qp::solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
        solver.solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
        assert_eq!(one, solver.solution());
    }
}

type Qp = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// Random feasible strictly convex QP: G = M M' + 0.1 I, constraints through a random
/// feasible point (some active there, some slack).
fn random_qp(rng: &mut ChaCha8Rng) -> Qp {
    let n = rng.random_range(1..=12usize);
    let meq = rng.random_range(0..=n / 2);
    let min = rng.random_range(0..=4 * n);
    let m: Vec<f64> = (0..n * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let mut g = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            g[i * n + j] = (0..n).map(|k| m[i * n + k] * m[j * n + k]).sum::<f64>()
                + if i == j { 0.1 } else { 0.0 };
        }
    }
    let a: Vec<f64> = (0..n).map(|_| rng.random_range(-5.0..5.0)).collect();
    let xf: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let ceq: Vec<f64> = (0..meq * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let beq: Vec<f64> = (0..meq)
        .map(|k| (0..n).map(|j| ceq[k * n + j] * xf[j]).sum())
        .collect();
    let cin: Vec<f64> = (0..min * n).map(|_| rng.random_range(-1.0..1.0)).collect();
    let bin: Vec<f64> = (0..min)
        .map(|k| (0..n).map(|j| cin[k * n + j] * xf[j]).sum::<f64>() - rng.random_range(0.0..0.5))
        .collect();
    (g, a, ceq, beq, cin, bin)
}

/// 300 random QPs: GI against clarabel's interior point method, plus our own KKT check.
#[test]
fn random_qps_agree_with_clarabel() {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(20260101);
    let mut solver = QpSolver::new(1);
    for case in 0..300 {
        let (g, a, ceq, beq, cin, bin) = random_qp(&mut rng);
        let n = a.len();
        let (meq, min) = (beq.len(), bin.len());
        solver.solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
        let ours = solver.solution();
        // GI is exact up to rounding: KKT residual at the level of a few hundred ulps of the
        // data (entries O(1), G condition number up to ~1e3 for these sizes).
        let res = kkt(&g, &a, &ceq, &beq, &cin, &bin, &ours);
        assert!(res < 1e-9, "case {case}: KKT residual {res}");

        // clarabel: Ax + s = b, s in {0}^meq x R+^min; Cin x >= bin  <=>  -Cin x + s = -bin.
        let rows: Vec<Vec<f64>> = (0..n).map(|i| g[i * n..(i + 1) * n].to_vec()).collect();
        let p = CscMatrix::from(&rows);
        let mut arows: Vec<Vec<f64>> = (0..meq).map(|k| ceq[k * n..(k + 1) * n].to_vec()).collect();
        arows.extend((0..min).map(|k| {
            cin[k * n..(k + 1) * n]
                .iter()
                .map(|v| -v)
                .collect::<Vec<f64>>()
        }));
        let mut b = beq.clone();
        b.extend(bin.iter().map(|v| -v));
        let amat = if arows.is_empty() {
            CscMatrix::zeros((0, n))
        } else {
            CscMatrix::from(&arows)
        };
        let cones = [
            SupportedConeT::ZeroConeT(meq),
            SupportedConeT::NonnegativeConeT(min),
        ];
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-11)
            .tol_gap_rel(1e-11)
            .tol_feas(1e-11)
            .build()
            .unwrap();
        let mut ip = DefaultSolver::new(&p, &a, &amat, &b, &cones, settings).unwrap();
        ip.solve();
        assert!(
            matches!(
                ip.solution.status,
                SolverStatus::Solved | SolverStatus::AlmostSolved
            ),
            "case {case}: clarabel {:?}",
            ip.solution.status
        );
        // The interior point stops at gap 1e-11: objectives agree to ~1e-9 relative, and x
        // (strongly convex, modulus >= 0.1) to ~sqrt(gap / 0.1) ~ 1e-5 in the worst case;
        // observed agreement is far tighter, the bounds keep a safety margin.
        let fo = ours.obj;
        let fc = ip.solution.obj_val;
        assert!(
            (fo - fc).abs() <= 1e-8 * (1.0 + fc.abs()),
            "case {case}: obj {fo} vs {fc}"
        );
        assert!(
            close(&ours.x, &ip.solution.x, 1e-5),
            "case {case}: x {:?} vs {:?}",
            ours.x,
            ip.solution.x
        );
    }
}

/// Warm starts: hinting the optimal active set is used and reproduces the cold solution;
/// a random (mostly wrong) hint also ends at the same solution.
#[test]
fn warm_start_gives_the_cold_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(4242);
    let mut cold = QpSolver::new(1);
    let mut warm = QpSolver::new(1);
    let (mut used, mut hinted) = (0, 0);
    for case in 0..200 {
        let (g, a, ceq, beq, cin, bin) = random_qp(&mut rng);
        cold.solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
        let c = cold.solution();
        let hint = c.active.clone();
        warm.solve_with_hint(&g, &a, &ceq, &beq, &cin, &bin, &hint)
            .unwrap();
        if !hint.is_empty() {
            hinted += 1;
            used += usize::from(warm.warm_started());
        }
        let w = warm.solution();
        // Same minimiser of a strictly convex QP, reached along a different path: rounding
        // differences only.
        assert!(
            close(&w.x, &c.x, 1e-9),
            "case {case}: {:?} vs {:?}",
            w.x,
            c.x
        );
        assert!(
            kkt(&g, &a, &ceq, &beq, &cin, &bin, &w) < 1e-9,
            "case {case}"
        );
        let m = bin.len();
        let random: Vec<usize> = (0..m)
            .filter(|_| rng.random_range(0.0..1.0) < 0.2)
            .collect();
        warm.solve_with_hint(&g, &a, &ceq, &beq, &cin, &bin, &random)
            .unwrap();
        let w = warm.solution();
        assert!(close(&w.x, &c.x, 1e-9), "case {case} (random hint)");
        assert!(
            kkt(&g, &a, &ceq, &beq, &cin, &bin, &w) < 1e-9,
            "case {case} (random hint)"
        );
    }
    // With the exact active set as hint the warm start must be accepted every time.
    assert_eq!(
        used, hinted,
        "warm start used in {used} of {hinted} hinted cases"
    );
    assert!(hinted > 150, "{hinted}");
}

/// Re-solving with new right-hand sides from the last solve's factorisation and active set
/// (`resolve_with_rhs`, what a second-order correction does) gives the fresh solution:
/// small changes (the SOC case: the active set carries over) and large ones (it may not;
/// then `false` and a fresh solve).
#[test]
fn resolve_with_new_rhs_gives_the_fresh_solution() {
    let mut rng = ChaCha8Rng::seed_from_u64(777);
    let mut fresh = QpSolver::new(1);
    let mut reused = QpSolver::new(1);
    let (mut carried, mut tried) = (0, 0);
    for case in 0..300 {
        let (g, a, ceq, beq, cin, bin) = random_qp(&mut rng);
        reused.solve(&g, &a, &ceq, &beq, &cin, &bin).unwrap();
        let scale = if case % 2 == 0 { 1e-3 } else { 0.3 };
        let beq2: Vec<f64> = beq
            .iter()
            .map(|b| b + scale * rng.random_range(-1.0..1.0))
            .collect();
        let bin2: Vec<f64> = bin
            .iter()
            .map(|b| b + scale * rng.random_range(-1.0..1.0))
            .collect();
        // changed equalities may make the QP infeasible: only compare solvable cases
        if fresh.solve(&g, &a, &ceq, &beq2, &cin, &bin2).is_err() {
            continue;
        }
        let f = fresh.solution();
        tried += 1;
        match reused.resolve_with_rhs(&a, &ceq, &beq2, &cin, &bin2) {
            Ok(true) => {
                carried += 1;
                let r = reused.solution();
                // the same minimiser of a strictly convex QP along another path: rounding
                assert!(
                    close(&r.x, &f.x, 1e-9),
                    "case {case}: {:?} vs {:?}",
                    r.x,
                    f.x
                );
                assert!(
                    kkt(&g, &a, &ceq, &beq2, &cin, &bin2, &r) < 1e-9,
                    "case {case}"
                );
            }
            Ok(false) => {}
            Err(e) => panic!("case {case}: {e}"),
        }
    }
    // Small changes almost always keep the active set's multipliers non-negative.
    assert!(tried > 200 && carried > tried / 2, "{carried} of {tried}");
}

//! Method II on P_m (the azimuth minimax, symmetric parameterisation) over the paper's 200
//! Monte-Carlo trials, as `incal reproduce` runs them (Method II started from Method I's
//! fit of the same trial): every trial ends at a KKT point, and no trial ends at a higher
//! minimax value than the solver reached before the repeated second-order corrections
//! and the rescaled restart (the values recorded below).
//!
//! Release speed (about 1 s); in debug it takes minutes, so it is ignored by default:
//! `cargo test -p calib --release --test method_ii_paper -- --ignored`

use calib::{FitData, Method, MethodI, MethodII, Objective, Termination};
use model::Parameterisation;
use simulator::{Scenario, Simulator, derive_seed};

/// The seed of `experiments/paper.toml`; trial `t` is seeded by `derive_seed(7, &[t])`, as
/// the runner's `Plan::trial_seed` does.
const PAPER_SEED: u64 = 7;
const TRIALS: usize = 200;

/// The minimax value `t = max_i |e_i|` (radians) of each trial as Method II ended before
/// (commit 196d9a5: one second-order correction, no restart, no whitening): 193 at a
/// KKT point, 6 at the 200-iteration cap, 1 with a failed line search.
const T_BEFORE: [f64; TRIALS] = [
    4.417691473417e-3,
    4.193395085301e-3,
    4.418612308736e-3,
    3.828226755048e-3,
    4.532889219857e-3,
    4.724028482965e-3,
    4.020333579626e-3,
    3.895919948740e-3,
    4.403797309011e-3,
    3.713280177827e-3,
    3.701978759899e-3,
    4.192201137232e-3,
    4.788694493059e-3,
    4.626064163945e-3,
    3.695008830981e-3,
    3.884112960440e-3,
    4.730162930725e-3,
    4.525065019290e-3,
    4.031690232076e-3,
    4.330971997443e-3,
    3.597919358035e-3,
    4.336644333633e-3,
    4.687478682349e-3,
    4.084587073608e-3,
    4.813715895444e-3,
    6.229903712580e-3,
    4.513074188540e-3,
    4.352308233185e-3,
    6.210295558428e-3,
    3.842310937245e-3,
    3.773285682420e-3,
    3.727246257222e-3,
    4.550455332984e-3,
    4.093654836875e-3,
    5.137614089032e-3,
    4.876513215620e-3,
    6.223078900633e-3,
    5.198419523196e-3,
    4.809866111337e-3,
    4.975607652368e-3,
    6.076922607226e-3,
    5.135780981971e-3,
    4.973823893119e-3,
    3.978026120740e-3,
    6.519536671910e-3,
    4.618070171694e-3,
    5.275330291517e-3,
    4.856137203263e-3,
    3.910728541402e-3,
    4.417022328332e-3,
    4.189204318719e-3,
    3.841674097866e-3,
    5.476523307270e-3,
    3.486338725710e-3,
    4.476003468140e-3,
    5.430144996178e-3,
    3.631046128287e-3,
    4.936169753055e-3,
    7.073170432546e-3,
    4.943952395698e-3,
    4.780653630348e-3,
    3.956883939912e-3,
    4.782692165456e-3,
    4.785766432947e-3,
    4.534671295968e-3,
    5.799497235103e-3,
    4.559839756235e-3,
    4.661120880164e-3,
    4.166875362787e-3,
    4.425629526088e-3,
    4.310495485518e-3,
    4.555787212924e-3,
    4.842092965877e-3,
    4.193998985176e-3,
    4.993158262690e-3,
    4.097867028062e-3,
    4.844062626353e-3,
    3.516328083803e-3,
    4.069744226153e-3,
    3.516534127621e-3,
    3.449133210178e-3,
    4.234143102459e-3,
    4.894503629304e-3,
    4.228239502798e-3,
    4.216613225118e-3,
    5.751321455110e-3,
    6.464551491870e-3,
    4.311157739020e-3,
    4.351253058254e-3,
    5.691578294953e-3,
    4.086530929421e-3,
    4.534318506011e-3,
    5.207004188906e-3,
    5.441595710185e-3,
    3.785104333698e-3,
    5.036799554368e-3,
    4.122714187180e-3,
    3.882033909562e-3,
    4.026017538449e-3,
    4.327020642081e-3,
    4.725695482555e-3,
    4.505842668528e-3,
    4.218228711874e-3,
    5.359571151616e-3,
    5.019020968648e-3,
    4.596696661602e-3,
    4.123305104383e-3,
    5.229670894337e-3,
    3.988597491834e-3,
    3.328825729829e-3,
    4.095696117940e-3,
    4.513045951771e-3,
    5.278213819985e-3,
    3.806386318312e-3,
    3.917571734001e-3,
    5.386310855522e-3,
    3.683601145391e-3,
    4.798516398590e-3,
    4.287061413889e-3,
    4.640916317874e-3,
    3.922387565854e-3,
    4.088734051033e-3,
    5.492839677342e-3,
    4.362216284313e-3,
    3.678035326663e-3,
    4.376150859662e-3,
    3.786259983197e-3,
    4.509950493593e-3,
    4.371029655487e-3,
    4.355368375995e-3,
    4.647724757783e-3,
    4.164310982129e-3,
    3.905029724120e-3,
    4.046195680135e-3,
    4.137445796671e-3,
    8.660642670125e-3,
    3.656945569494e-3,
    4.189670882287e-3,
    4.423085698251e-3,
    4.447287949494e-3,
    5.562560043728e-3,
    4.341570810862e-3,
    4.256788847289e-3,
    3.927606081724e-3,
    5.010660687270e-3,
    4.166505601003e-3,
    4.771540420622e-3,
    4.626622272234e-3,
    5.508121251837e-3,
    5.383547208114e-3,
    4.180755693029e-3,
    5.049302369894e-3,
    4.193919489713e-3,
    4.344061443774e-3,
    3.688756397201e-3,
    4.903263325036e-3,
    5.013476597085e-3,
    4.656605660635e-3,
    5.054500367945e-3,
    4.410225759392e-3,
    3.947720062198e-3,
    5.585160894789e-3,
    7.269075970060e-3,
    6.105416485667e-3,
    3.623929817770e-3,
    3.679283049910e-3,
    4.558829801433e-3,
    4.137289692473e-3,
    6.212567034158e-3,
    4.781186832424e-3,
    4.960422628719e-3,
    5.045024283658e-3,
    4.418773518006e-3,
    4.604332058251e-3,
    4.063032088404e-3,
    3.439900588910e-3,
    3.589116977900e-3,
    4.147753689881e-3,
    4.204076919948e-3,
    6.154743853354e-3,
    4.188340916687e-3,
    4.870190214188e-3,
    5.241429529027e-3,
    4.791651868752e-3,
    3.882640661490e-3,
    4.331190694651e-3,
    4.374172710464e-3,
    4.099224710408e-3,
    3.939754549981e-3,
    5.087055937184e-3,
    3.873390978229e-3,
    3.568344048499e-3,
    4.262990925860e-3,
    4.624774054901e-3,
    5.551335814515e-3,
    5.210959985961e-3,
    4.668568558938e-3,
    4.934680843975e-3,
    4.485363865064e-3,
    4.600690836317e-3,
];

/// Relative slack on `T_BEFORE`: both solvers stop at a KKT residual of 1e-8 in the scaled
/// problem (`t` ~ 1 at the start), so each `t` is known to about 1e-8 relative; the
/// vertices of P_m are ill-conditioned (the weak direction is ~1/1800 of the strongest),
/// which the factor 10 allows for. A different local minimum is 1e-5 to 1e-3 higher.
const T_RTOL: f64 = 1e-7;

struct Outcome {
    termination: Termination,
    status: String,
    /// The minimax value `max_i |e_i|` on the training set, radians.
    t: f64,
    iterations: usize,
    nfev: usize,
    /// Solve times of Method I and Method II, seconds.
    times: (f64, f64),
}

fn run_trials() -> Vec<Outcome> {
    let sim = Simulator::new(&Scenario::paper()).expect("the paper scenario is valid");
    let m1 = MethodI::new(Objective::Azimuth, Parameterisation::Symmetric);
    let m2 = MethodII::new(Objective::Azimuth, Parameterisation::Symmetric);
    (0..TRIALS)
        .map(|t| {
            let trial = sim.trial(derive_seed(PAPER_SEED, &[t as u64]));
            let tilt = trial.train_tilt.observations();
            let az = trial.train_azimuth.observations();
            let data = FitData {
                tilt: &tilt,
                azimuth: &az,
            };
            let f1 = m1.fit(&data).expect("Method I fits every paper trial");
            let f2 = m2
                .fit_from(&data, Some(&f1))
                .expect("Method II fits every paper trial");
            let s = &f2.report.stages[0];
            Outcome {
                termination: s.termination,
                status: s.status.clone(),
                t: s.final_cost,
                iterations: s.iterations,
                nfev: s.nfev,
                times: (f1.report.stages[0].time_s, s.time_s),
            }
        })
        .collect()
}

#[test]
#[ignore = "release speed: cargo test -p calib --release --test method_ii_paper -- --ignored"]
fn method_ii_pm_ends_at_a_kkt_point_in_every_paper_trial_no_higher_than_before() {
    let out = run_trials();
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    for o in &out {
        *counts.entry(o.termination.name().to_string()).or_default() += 1;
    }
    let iterations: usize = out.iter().map(|o| o.iterations).sum();
    let nfev: usize = out.iter().map(|o| o.nfev).sum();
    let (t1, t2) = out
        .iter()
        .fold((0.0, 0.0), |(a, b), o| (a + o.times.0, b + o.times.1));
    eprintln!(
        "terminations {counts:?}, {iterations} SQP iterations and {nfev} evaluations over {TRIALS} trials; solve time {:.3} ms (Method I) + {:.3} ms (Method II) per trial",
        1e3 * t1 / TRIALS as f64,
        1e3 * t2 / TRIALS as f64
    );
    let not_kkt: Vec<String> = out
        .iter()
        .enumerate()
        .filter(|(_, o)| o.termination != Termination::Converged)
        .map(|(i, o)| format!("trial {i}: {}", o.status))
        .collect();
    assert!(
        not_kkt.is_empty(),
        "{} of {TRIALS} not at a KKT point:\n{}",
        not_kkt.len(),
        not_kkt.join("\n")
    );
    let higher: Vec<String> = out
        .iter()
        .zip(T_BEFORE)
        .enumerate()
        .filter(|(_, (o, before))| o.t > before * (1.0 + T_RTOL))
        .map(|(i, (o, before))| {
            format!(
                "trial {i}: t = {:.12e} > {before:.12e} ({:+.2e} relative)",
                o.t,
                o.t / before - 1.0
            )
        })
        .collect();
    assert!(
        higher.is_empty(),
        "{} of {TRIALS} end higher than before:\n{}",
        higher.len(),
        higher.join("\n")
    );
}

//! The equilibrium test of a search (`numerics.equilibrium_test`): with `load_change` a search
//! ends once no grain's characteristic stress over strength has moved by more than
//! `numerics.load_change_tolerance` between two checks, never at its first check, and falls
//! back to the unbalanced force where no grain can break; the default leaves every run as
//! it was.

use dembreak::oedometer::config::EquilibriumTest;
use dembreak::oedometer::simulation::Equilibrium;
use dembreak::oedometer::{SceneConfig, Simulation};

/// 150 grains of 2 mm in a 12 mm cylinder, density scaling 100, loaded to 0.5 MPa with a
/// loose stress tolerance, so that the balance half of the test decides.
fn loaded(test: EquilibriumTest, tol: f64) -> Simulation {
    let mut c = SceneConfig::default();
    c.sample.n_particles = 150;
    c.sample.cylinder_diameter = 0.012;
    c.sample.prep_platen_speed = 2.0;
    c.numerics.density_scale = 100.0;
    c.numerics.equilibrium_test = test;
    c.numerics.load_change_tolerance = tol;
    c.loading.stress_tolerance = 0.5;
    c.loading.unbalanced_force_tolerance = 1e-3;
    c.loading.max_equilibrium_steps = 3000;
    let mut sim = Simulation::new(c).unwrap();
    sim.target = 0.5e6;
    sim
}

fn steps_to_equilibrium(sim: &mut Simulation) -> (Equilibrium, u64) {
    let s0 = sim.world.steps;
    let eq = sim.equilibrate(None).unwrap();
    (eq, sim.world.steps - s0)
}

#[test]
fn a_load_change_search_passes_at_its_second_check_at_the_earliest_and_never_below_any_change() {
    let every = SceneConfig::default().loading.check_interval;
    // A tolerance no ratio change reaches: the first check has nothing to compare with, the
    // second passes.
    let (eq, steps) = steps_to_equilibrium(&mut loaded(EquilibriumTest::LoadChange, 1e9));
    assert_eq!((eq, steps), (Equilibrium::Reached, 2 * every));
    // A tolerance below every change of a packing still moving under the platen: the step
    // limit.
    let (eq, steps) = steps_to_equilibrium(&mut loaded(EquilibriumTest::LoadChange, 1e-15));
    assert_eq!((eq, steps), (Equilibrium::StepLimit, 3000));
}

#[test]
fn a_load_change_search_ends_when_the_ratios_of_two_checks_agree_within_its_tolerance() {
    let tol = 0.01;
    let mut sim = loaded(EquilibriumTest::LoadChange, tol);
    let every = sim.config.loading.check_interval;
    let (eq, _) = steps_to_equilibrium(&mut sim);
    assert_eq!(eq, Equilibrium::Reached);
    // The search stopped at the first check (after its first) whose ratios agree with the
    // previous check's and whose stress is within tolerance: redo it check by check.
    let mut again = loaded(EquilibriumTest::LoadChange, tol);
    let mut prev = again.load_ratios();
    let mut checks = 0;
    loop {
        again.servo_steps(every).unwrap();
        let now = again.load_ratios();
        checks += 1;
        let moved = prev
            .iter()
            .zip(&now)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let stress_ok = (again.sigma_v() - again.target).abs() <= 0.5 * again.target;
        if checks >= 2 && moved <= tol && stress_ok {
            break;
        }
        assert!(checks < 30, "no agreement in 30 checks");
        prev = now;
    }
    assert_eq!(again.world.steps, sim.world.steps);
    assert_eq!(again.world.particles.position, sim.world.particles.position);
}

#[test]
fn without_breakage_the_load_change_test_is_the_unbalanced_force_test() {
    let run = |test| {
        let mut sim = loaded(test, 0.01);
        sim.weibull = None;
        steps_to_equilibrium(&mut sim)
    };
    assert_eq!(
        run(EquilibriumTest::LoadChange),
        run(EquilibriumTest::UnbalancedForce)
    );
}

#[test]
fn a_fire_search_reaches_the_same_kind_of_equilibrium_and_gives_the_scene_its_damping_back() {
    use dembreak::oedometer::config::Relaxation;
    let run = |relaxation| {
        let mut sim = loaded(EquilibriumTest::UnbalancedForce, 0.01);
        sim.config.numerics.relaxation = relaxation;
        let damping = sim.world.params.local_damping;
        let (eq, steps) = steps_to_equilibrium(&mut sim);
        assert_eq!(sim.world.params.local_damping, damping);
        assert!(damping > 0.0);
        let x = sim.world.particles.position.clone();
        (
            eq,
            steps,
            sim.world.unbalanced_force_ratio(),
            sim.sigma_v(),
            x,
        )
    };
    let (eq_d, _, ufr_d, _, x_d) = run(Relaxation::Damping);
    let (eq_f, steps_f, ufr_f, sigma_f, x_f) = run(Relaxation::Fire);
    assert_eq!((eq_d, eq_f), (Equilibrium::Reached, Equilibrium::Reached));
    assert!(ufr_d <= 1e-3 && ufr_f <= 1e-3, "{ufr_d} {ufr_f}");
    assert!((sigma_f / 0.5e6 - 1.0).abs() <= 0.5);
    // The rule acted (another path to equilibrium), and the same way twice.
    assert_ne!(x_d, x_f);
    let again = run(Relaxation::Fire);
    assert_eq!((again.1, &again.4), (steps_f, &x_f), "deterministic");
}

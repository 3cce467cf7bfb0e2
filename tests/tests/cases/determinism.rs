// Determinism and energy closure of the reference model. Included once per precision.

/// The same model run twice gives the same bits.
#[test]
fn same_model_same_digest() {
    let a = rc::demo::reference_digest(3000).unwrap();
    let b = rc::demo::reference_digest(3000).unwrap();
    assert_eq!(a, b);
    // And the digest does see the state: one step more changes it.
    assert_ne!(a, rc::demo::reference_digest(3001).unwrap());
}

/// Golden digest of the reference model after 3000 steps.
///
/// A mismatch means the solver's arithmetic changed: the order of a sum, a formula, a
/// constant, the libm version, or the compiler contracting floating-point operations. If the
/// change was intended (a physics fix or a deliberate reordering), update the constant in
/// the same commit and say why in its message; the firmware test will follow automatically
/// (it compares against the host, not against this constant). If it was not intended, it is
/// a determinism bug.
#[test]
fn golden_digest() {
    let got = rc::demo::reference_digest(3000).unwrap();
    assert_eq!(got, GOLDEN, "golden digest changed: {got:#018x} (see the comment above)");
}

/// The energy balance of the reference model closes: kinetic + strain + gravitational +
/// dissipated (contact damping, friction, bond damping) stays equal to its start value. With
/// velocity Verlet and trapezoidal work the balance error shrinks with dt. Measured on the
/// 2 × 2 net: 1.3e-4 J (f64) and 3.5e-2 J (f32, rounding of the stiff wire bonds' energy)
/// against 2.4 J dissipated in 40,000 steps; the bound is 1 % of the energy dissipated in f64
/// (~190× margin) and 3 % in f32 (2× margin: the f32 error is 1.5 %).
#[test]
fn energy_balance_closes() {
    let mut storage = rc::demo::DemoStorage::new();
    let mut w = World::new(storage.buffers(), Params::new(rc::demo::DT)).unwrap();
    rc::demo::build(&mut w).unwrap();
    w.prepare().unwrap();
    let e0 = w.energy().balance() as f64;
    let mut worst: f64 = 0.0;
    for _ in 0..40 {
        w.run(1000).unwrap();
        worst = worst.max((w.energy().balance() as f64 - e0).abs());
    }
    let dissipated = w.energy().dissipated() as f64;
    assert!(dissipated > 0.01, "the run must dissipate something to be a test: {dissipated}");
    assert!(worst < tol(0.01, 0.03) * dissipated, "balance error {worst:e} J against {dissipated:e} J dissipated");
}

/// The reference model does what its doc promises within the firmware's 1000 steps: the
/// ball reaches the net and touches the wire of at least two rings at once,
/// and the net slows it (free fall would take it from −2 to −2.02 m/s).
#[test]
fn reference_model_exercises_contacts() {
    let mut storage = rc::demo::DemoStorage::new();
    let mut w = World::new(storage.buffers(), Params::new(rc::demo::DT)).unwrap();
    rc::demo::build(&mut w).unwrap();
    let ball = w.node_count() - 1;
    let mut most = 0;
    for _ in 0..1000 {
        most = most.max(w.step().unwrap().active_contacts);
    }
    let vz = w.node(ball).vel.z as f64;
    assert!(most >= 2, "at most {most} contacts touched at once");
    assert!(vz > -2.0, "the ball was not slowed by the net: vz = {vz} m/s");
}

/// Golden digest of the coarse twin after its whole impact (`demo::COARSE_STEPS`); the
/// firmware's timing binary reproduces the f32 one (firmware_qemu.rs). Same rule as
/// [`golden_digest`] when it changes.
#[test]
fn coarse_twin_golden_digest() {
    let got = rc::demo::coarse_digest(rc::demo::COARSE_STEPS).unwrap();
    assert_eq!(got, COARSE_GOLDEN, "coarse twin digest changed: {got:#018x}");
}

/// The coarse twin does what its doc promises within `COARSE_STEPS`: the ball strikes, the
/// net stops it (its velocity turns upward) and throws it back up (at the end it moves up at
/// more than half its 2 m/s strike speed; the light net stays draped over it), no bond breaks,
/// and the energy balance closes. Measured: the ball turns at 0.155 s and moves up at
/// 1.97 m/s at 0.2 s; balance error 0.11 J (f64) against the ball's 222 J; bound 0.5 % of that
/// (10× margin in f64, room for the f32 rounding of the bonds' strain energy).
#[test]
fn coarse_twin_catches_and_throws_back_the_ball() {
    let mut storage = rc::demo::CoarseStorage::new();
    let mut w = World::new(storage.buffers(), Params::new(rc::demo::COARSE_DT)).unwrap();
    rc::demo::build_coarse(&mut w).unwrap();
    w.prepare().unwrap();
    let ball = w.node_count() - 1;
    let e0 = w.energy().balance() as f64;
    let impact = w.energy().kinetic as f64;
    let (mut worst, mut slowest) = (0.0f64, f64::INFINITY);
    for k in 0..rc::demo::COARSE_STEPS {
        w.step().unwrap();
        slowest = slowest.min((w.node(ball).vel.z as f64).abs());
        if k % 100 == 0 {
            worst = worst.max((w.energy().balance() as f64 - e0).abs());
        }
    }
    let vz = w.node(ball).vel.z as f64;
    assert!(slowest < 0.1, "the net never stopped the ball (slowest |vz| {slowest} m/s)");
    assert!(vz > 1.0, "the net did not throw the ball back up: vz = {vz} m/s at the end");
    assert_eq!(w.bonds_broken(), 0);
    assert!(worst < 0.005 * impact, "balance error {worst:e} J against {impact:e} J");
}

/// The link tier's rockfall barrier (`ring.model = "link"`), hanging: its digest after
/// `steps` settle steps at the stability estimate.
fn link_barrier_digest(steps: u32) -> u64 {
    use rc::model::flume::{self, capacity, loop_capacity, RockfallParams};
    let mut p = RockfallParams::default();
    p.ring.model = rc::model::RingModel::Link;
    let mut st = rc::VecStorage::new(capacity(&p));
    let mut loops = rc::ring_loop::RingLoopStorage::new(loop_capacity(&p));
    let mut w = World::new(st.buffers(), Params::new(1.0)).unwrap();
    w.attach_ring_loops(loops.buffers()).unwrap();
    flume::build(&mut w, &p).unwrap();
    let mut prm = *w.params();
    prm.max_contact_speed = 12.0;
    prm.global_damping = p.procedure.settle_damping_per_s;
    w.set_params(prm);
    prm.dt = w.critical_dt();
    w.set_params(prm);
    w.run(steps).unwrap();
    w.digest()
}

/// Golden digest of the link tier's barrier after 2000 settle steps (what a mismatch means:
/// [`golden_digest`]).
#[test]
fn link_barrier_golden_digest() {
    let got = link_barrier_digest(2000);
    assert_eq!(got, LINK_GOLDEN, "link barrier digest changed: {got:#018x}");
    assert_eq!(got, link_barrier_digest(2000), "the same model, the same bits");
}

//! Save, step h, restore, re-step as two h/2: the same trajectory as a fresh run with that
//! step pattern (a master's step rejection), coupled and per FMU.
use reliability::sim::{Coupled, drive, init_ok, outputs};
use reliability::{Inst, OK, Which, bits};

#[test]
fn rollback_and_halved_steps_match_a_fresh_run() {
    let h = 1e-3;
    for w in Which::BOTH {
        let fresh = Inst::new(w, "fresh");
        init_ok(&fresh, None, None);
        let rolled = Inst::new(w, "rolled");
        init_ok(&rolled, None, None);
        let (mut ta, mut tb) = (0.0f64, 0.0f64);
        for k in 0..300 {
            if k % 7 == 3 {
                let mut s = rolled.get_state_ok();
                assert_eq!(drive(&rolled, tb, h), OK);
                assert_eq!(rolled.set_fmu_state(s), OK);
                assert_eq!(rolled.free_fmu_state(&mut s), OK);
                for _ in 0..2 {
                    assert_eq!(drive(&rolled, tb, h / 2.0), OK);
                    assert_eq!(drive(&fresh, ta, h / 2.0), OK);
                    ta += h / 2.0;
                    tb += h / 2.0;
                }
            } else {
                assert_eq!(drive(&rolled, tb, h), OK);
                assert_eq!(drive(&fresh, ta, h), OK);
                ta += h;
                tb += h;
            }
            assert_eq!(
                bits(&outputs(&rolled)),
                bits(&outputs(&fresh)),
                "{w:?} step {k}"
            );
        }
    }
}

#[test]
fn coupled_rollback_matches_a_fresh_run() {
    let h = 1e-3;
    let mut fresh = Coupled::new("fresh", None, true);
    let mut rolled = Coupled::new("rolled", None, true);
    for k in 0..2000 {
        if k % 11 == 5 {
            let (mut sc, mut sp) = (rolled.ctrl.get_state_ok(), rolled.plant.get_state_ok());
            let t = rolled.t;
            rolled.step(h).unwrap();
            assert_eq!(rolled.ctrl.set_fmu_state(sc), OK);
            assert_eq!(rolled.plant.set_fmu_state(sp), OK);
            rolled.t = t;
            rolled.ctrl.free_fmu_state(&mut sc);
            rolled.plant.free_fmu_state(&mut sp);
            let a = [rolled.step(h / 2.0).unwrap(), rolled.step(h / 2.0).unwrap()];
            let b = [fresh.step(h / 2.0).unwrap(), fresh.step(h / 2.0).unwrap()];
            assert_eq!(bits(&a.concat()), bits(&b.concat()), "step {k}");
        } else {
            let a = rolled.step(h).unwrap();
            let b = fresh.step(h).unwrap();
            assert_eq!(bits(&a), bits(&b), "step {k}");
        }
    }
}

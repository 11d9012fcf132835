//! FMU state get/set and serialize/deserialize: exact round trips, and every bad blob or
//! foreign/freed state pointer refused with fmi2Error, never a crash.
use rand::{Rng, SeedableRng, rngs::StdRng};
use reliability::sim::{init_ok, record};
use reliability::{ERROR, Inst, OK, Which};

const H: f64 = 1e-3;

fn started(w: Which, name: &str) -> (Inst, Vec<Vec<u64>>) {
    let inst = Inst::new(w, name);
    init_ok(&inst, None, None);
    let rec = record(&inst, 0, H, 300);
    (inst, rec)
}

#[test]
fn get_set_state_continues_bit_identically() {
    for w in Which::BOTH {
        let (inst, _) = started(w, "getset");
        let mut s = inst.get_state_ok();
        let a = record(&inst, 300, H, 1000);
        assert_eq!(inst.set_fmu_state(s), OK);
        let b = record(&inst, 300, H, 1000);
        assert!(a == b, "{w:?}: continuation after fmi2SetFMUstate differs");
        // into another instance of the same FMU
        let other = Inst::new(w, "other");
        assert_eq!(other.set_fmu_state(s), OK, "{}", other.take_text());
        assert!(
            record(&other, 300, H, 1000) == a,
            "{w:?}: other instance differs"
        );
        // update in place (GetFMUstate with a non-null state)
        let st = unsafe { inst.lib.table.fmi2GetFMUstate(inst.c, &mut s) };
        assert_eq!(st, OK);
        let c = record(&inst, 1300, H, 200);
        assert_eq!(inst.set_fmu_state(s), OK);
        assert!(record(&inst, 1300, H, 200) == c);
        assert_eq!(inst.free_fmu_state(&mut s), OK);
        assert!(s.is_null());
    }
}

#[test]
fn serialize_deserialize_continues_bit_identically() {
    for w in Which::BOTH {
        let (inst, _) = started(w, "ser");
        let mut s = inst.get_state_ok();
        let (st, blob) = inst.serialize_fmu_state(s);
        assert_eq!(st, OK);
        let a = record(&inst, 300, H, 1000);
        // into a fresh instance, through the bytes only
        let fresh = Inst::new(w, "fresh");
        let (st, mut d) = fresh.deserialize_fmu_state(&blob);
        assert_eq!(st, OK, "{}", fresh.take_text());
        assert_eq!(fresh.set_fmu_state(d), OK);
        assert!(
            record(&fresh, 300, H, 1000) == a,
            "{w:?}: deserialized continuation differs"
        );
        // and serialize(deserialize(blob)) == blob
        let (_, again) = fresh.serialize_fmu_state(d);
        assert_eq!(again, blob);
        assert_eq!(fresh.free_fmu_state(&mut d), OK);
        assert_eq!(inst.free_fmu_state(&mut s), OK);
    }
}

#[test]
fn bad_blobs_are_errors() {
    let mut rng = StdRng::seed_from_u64(7);
    for w in Which::BOTH {
        let (inst, _) = started(w, "blobs");
        let mut s = inst.get_state_ok();
        let (_, blob) = inst.serialize_fmu_state(s);
        let (other, _) = started(w.other(), "foreign");
        let os = other.get_state_ok();
        let (_, foreign) = other.serialize_fmu_state(os);
        let probe = Inst::new(w, "probe");
        let check = |bytes: &[u8], what: &str| {
            let (st, p) = probe.deserialize_fmu_state(bytes);
            assert_eq!(st, ERROR, "{w:?}: {what} accepted");
            assert!(p.is_null(), "{what}: a state was returned");
            let text = probe.take_text();
            assert!(text.contains("fmi2DeSerializeFMUstate"), "{what}: {text}");
        };
        for bit in 0..blob.len() * 8 {
            let mut b = blob.clone();
            b[bit / 8] ^= 1 << (bit % 8);
            check(&b, &format!("bit flip {bit}"));
        }
        for n in 0..blob.len() {
            check(&blob[..n], &format!("truncated to {n}"));
        }
        let mut longer = blob.clone();
        longer.push(0);
        check(&longer, "one byte appended");
        for k in 0..200 {
            let n = rng.gen_range(0..2 * blob.len());
            let mut b: Vec<u8> = (0..n).map(|_| rng.r#gen()).collect();
            if k % 2 == 0 && b.len() >= 8 {
                b[..8].copy_from_slice(b"FMI2STAT");
            }
            check(&b, "random bytes");
        }
        check(&foreign, "the other FMU's state");
        let text = {
            let _ = probe.deserialize_fmu_state(&foreign);
            probe.take_text()
        };
        assert!(text.contains("another FMU"), "{text}");
        // the instance still recovers: an intact blob restores it
        let (st, mut d) = probe.deserialize_fmu_state(&blob);
        assert_eq!(st, OK);
        assert_eq!(probe.set_fmu_state(d), OK);
        assert_eq!(probe.free_fmu_state(&mut d), OK);
        assert_eq!(inst.free_fmu_state(&mut s), OK);
    }
}

#[test]
fn foreign_and_freed_state_pointers_are_errors() {
    for w in Which::BOTH {
        let (inst, _) = started(w, "ptrs");
        let (other, _) = started(w.other(), "other-lib");
        let mut foreign = other.get_state_ok();
        assert_eq!(inst.set_fmu_state(foreign), ERROR);
        assert!(inst.take_text().contains("not from this FMU"));
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.free_fmu_state(&mut foreign), ERROR);
        assert_eq!(inst.reset(), OK);
        let mut size = 0usize;
        assert_eq!(
            unsafe {
                inst.lib
                    .table
                    .fmi2SerializedFMUstateSize(inst.c, foreign, &mut size)
            },
            ERROR
        );
        assert_eq!(inst.reset(), OK);
        let mut s = inst.get_state_ok();
        let stale = s;
        assert_eq!(inst.free_fmu_state(&mut s), OK);
        assert_eq!(inst.set_fmu_state(stale), ERROR);
        assert!(inst.take_text().contains("already freed"));
        let mut again = stale;
        assert_eq!(inst.free_fmu_state(&mut again), ERROR);
        assert_eq!(inst.set_fmu_state(std::ptr::null_mut()), ERROR);
        assert_eq!(
            unsafe { inst.lib.table.fmi2GetFMUstate(inst.c, std::ptr::null_mut()) },
            ERROR
        );
        assert_eq!(other.free_fmu_state(&mut foreign), OK);
    }
}

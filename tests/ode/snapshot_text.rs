//! Snapshots through text: `serde_json::to_string` / `from_str` with serde_json's default
//! features (no `float_roundtrip`) keep every `f64` bit for bit (they are written as their
//! bit patterns), NaN included, and the continued runs match the uninterrupted ones bit for bit.

use msph::ode::test_problems::Rober;
use msph::ode::{Bdf, BdfOptions, BdfSnapshot, Radau, RadauOptions, RadauSnapshot, Tolerance};
use serde_json::json;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

fn atol() -> Tolerance {
    Tolerance::PerComponent(vec![1e-10, 1e-14, 1e-10])
}

#[test]
fn bdf_continues_bit_for_bit_through_json_text() {
    let opts = BdfOptions::default().rtol(1e-6).atol(atol());
    let mut a = Bdf::new(Rober, 0.0, &[1.0, 0.0, 0.0], opts.clone()).unwrap();
    a.advance_to(3.7).unwrap();
    let text = serde_json::to_string(&a.snapshot()).unwrap();
    let snap: BdfSnapshot = serde_json::from_str(&text).unwrap();
    assert_eq!(snap, a.snapshot());
    let mut b = Bdf::from_snapshot(Rober, snap, opts.clone()).unwrap();
    for t in [10.0, 1e3, 1e6, 1e10] {
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        assert_eq!(bits(a.y()), bits(b.y()), "t = {t}");
    }
    assert_eq!(a.snapshot(), b.snapshot());
    assert_eq!(a.stats(), b.stats());

    // Other tolerances would change the run's meaning: refused, naming them.
    let snap: BdfSnapshot = serde_json::from_str(&text).unwrap();
    let looser = opts.rtol(1e-4);
    let e = Bdf::from_snapshot(Rober, snap, looser)
        .err()
        .expect("refused");
    assert!(e.to_string().contains("rtol"), "{e}");
}

#[test]
fn radau_continues_bit_for_bit_through_json_text() {
    let opts = RadauOptions::with_tolerances(1e-6, atol());
    let mut a = Radau::new(Rober, 0.0, &[1.0, 0.0, 0.0], opts.clone()).unwrap();
    a.advance_to(3.7).unwrap();
    let text = serde_json::to_string(&a.snapshot()).unwrap();
    let snap: RadauSnapshot = serde_json::from_str(&text).unwrap();
    assert_eq!(snap, a.snapshot());
    let mut b = Radau::from_snapshot(Rober, snap, opts).unwrap();
    for t in [10.0, 1e3, 1e6, 1e10] {
        a.advance_to(t).unwrap();
        b.advance_to(t).unwrap();
        assert_eq!(bits(a.y()), bits(b.y()), "t = {t}");
    }
    assert_eq!(a.snapshot(), b.snapshot());
}

/// NaN and infinities (which JSON cannot hold as numbers) and values whose shortest decimal
/// form serde_json's default parser reads back off by one unit survive the text.
#[test]
fn special_values_survive_text() {
    let mut a = Radau::new(Rober, 0.0, &[1.0, 0.0, 0.0], RadauOptions::default()).unwrap();
    a.advance_to(1.0).unwrap();
    // The fields are private: the values are put in through the serialised form.
    let mut v = serde_json::to_value(a.snapshot()).unwrap();
    let nan = f64::from_bits(0x7ff8_0000_dead_beef);
    v["err_acc"] = json!(nan.to_bits());
    v["theta"] = json!(f64::NEG_INFINITY.to_bits());
    // The value the default parser misreads (3.393340476562359e-9 back as ...592e-9).
    v["y"][1] = json!(3.3933404765623592e-9f64.to_bits());
    let s: RadauSnapshot = serde_json::from_value(v.clone()).unwrap();
    let back: RadauSnapshot = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
    let w = serde_json::to_value(&back).unwrap();
    assert_eq!(
        f64::from_bits(w["err_acc"].as_u64().unwrap()).to_bits(),
        nan.to_bits()
    );
    assert_eq!(
        f64::from_bits(w["theta"].as_u64().unwrap()),
        f64::NEG_INFINITY
    );
    assert_eq!(bits(back.y()), bits(s.y()));
    assert_eq!(back.y()[1], 3.3933404765623592e-9);
    assert_eq!(w["cont"], v["cont"]);
    assert_eq!(w, v);
}

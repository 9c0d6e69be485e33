//! The integrator's part of a checkpoint: the `integrator` item naming the method (`bdf` or
//! `radau`) and the `integrator_state` item, the method's whole state ([`IntegratorSnapshot`],
//! msph's opaque `BdfState` or `RadauState`) serialised through msph's `serde` feature as
//! compact JSON text. msph writes every `f64` of a state as the integer of its IEEE 754 bits,
//! so the text restores it bit for bit, NaN and infinities included; the field names make a
//! state of another shape (another msph version) a refusal naming the field, never a
//! misread.

use super::{CheckpointError, Reader, Writer};
use crate::state::IntegratorSnapshot;

/// Writes the `integrator` and `integrator_state` items.
pub(super) fn write_integrator(w: &mut Writer, s: &IntegratorSnapshot) {
    w.text("integrator", s.method().name());
    // The states hold numbers, vectors and flags only: serialising them cannot fail.
    let json = serde_json::to_string(s).expect("an integrator state serialises to JSON");
    w.text("integrator_state", &json);
}

/// Reads the state [`write_integrator`] wrote.
///
/// # Errors
/// [`CheckpointError::Malformed`]: a missing item, a state that does not parse (naming the
/// field and position), or a state of another method than the `integrator` item names.
pub(super) fn read_integrator(r: &Reader<'_>) -> Result<IntegratorSnapshot, CheckpointError> {
    let method = r.text("integrator")?;
    let state: IntegratorSnapshot = serde_json::from_str(&r.text("integrator_state")?)
        .map_err(|e| r.bad(format!("integrator_state: {e}")))?;
    if state.method().name() != method {
        return Err(r.bad(format!(
            "integrator_state holds a {} state, the integrator item says {method}",
            state.method().name()
        )));
    }
    Ok(state)
}

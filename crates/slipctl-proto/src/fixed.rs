//! Fixed-point scales: every physical value travels as an i16 count.

use crate::error::{EncodeError, EncodeErrorKind};

/// A fixed-point scale: `count = round_half_away(value_f32 · counts_per_unit)`, decoded as
/// `count as f32 / counts_per_unit` (a correctly rounded f32 division).
///
/// The usable counts are the symmetric range `-32767..=32767`: negating a value (the
/// mirror-mounted wheels 3 and 7) can then never overflow. The count `-32768` is never sent;
/// a decoder rejects a frame that carries it ([`crate::DecodeError::BadValue`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Counts per unit (the inverse of the LSB), e.g. 100 counts per rad/s.
    pub counts_per_unit: f32,
    /// The unit, for error messages and documentation.
    pub unit: &'static str,
}

/// Largest count magnitude used on the wire.
pub(crate) const MAX_COUNT: i16 = i16::MAX;

/// Wheel speed: LSB 0.01 rad/s, range ±327.67 rad/s.
///
/// The paper's 132 mm wheels at the 0.25 m/s running speed turn at 3.8 rad/s, so the range
/// leaves ×80 for a wheel spinning out, and 0.01 rad/s is 0.26 % of the running speed, finer
/// than a 1 kHz encoder difference can resolve.
pub const OMEGA: Scale = Scale {
    counts_per_unit: 100.0,
    unit: "rad/s",
};

/// Wheel-shaft torque: LSB 1 mN·m, range ±32.767 N·m.
///
/// A 22 kg vehicle on seven 66 mm-radius wheels needs about 1–3 N·m per wheel to climb;
/// 1 mN·m is well under the motor drivers' current resolution.
pub const TAU: Scale = Scale {
    counts_per_unit: 1000.0,
    unit: "N·m",
};

/// Angle (passive joints, tilt): LSB 1e-4 rad (0.0057°), range ±3.2767 rad, i.e. all of ±π.
pub const ANGLE: Scale = Scale {
    counts_per_unit: 10000.0,
    unit: "rad",
};

impl Scale {
    /// The largest magnitude that encodes, `32767 / counts_per_unit` \[unit\].
    pub fn max_value(&self) -> f32 {
        MAX_COUNT as f32 / self.counts_per_unit
    }

    /// The count for `value`, or an error naming `field` (and `index` for array fields).
    ///
    /// Never clamps: a non-finite value or one that rounds outside `±32767` is an error.
    pub fn encode(
        &self,
        field: &'static str,
        index: Option<u8>,
        value: f32,
    ) -> Result<i16, EncodeError> {
        let err = |kind| EncodeError {
            kind,
            field,
            index,
            value,
            scale: Some(*self),
        };
        if !value.is_finite() {
            return Err(err(EncodeErrorKind::NonFinite));
        }
        // Half away from zero, the same as the independent Python encoder in the tests.
        let count = libm::roundf(value * self.counts_per_unit);
        if !(-(MAX_COUNT as f32)..=MAX_COUNT as f32).contains(&count) {
            return Err(err(EncodeErrorKind::OutOfRange));
        }
        Ok(count as i16)
    }

    /// The value of `count` \[unit\]. `-32768` decodes too (to `-32768 / counts_per_unit`);
    /// rejecting it is the frame decoder's job.
    pub fn decode(&self, count: i16) -> f32 {
        count as f32 / self.counts_per_unit
    }

    /// `value` limited to the encodable range (NaN becomes 0). For a board that must report a
    /// measurement beyond the wire range; the host side never clamps.
    pub fn saturate(&self, value: f32) -> f32 {
        if value.is_nan() {
            return 0.0;
        }
        let max = self.max_value();
        value.clamp(-max, max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_worked_counts() {
        // 1.234 rad/s · 100 = 123.4 → 123; −1.235 rad/s → −123.5 → −124 (away from zero).
        assert_eq!(OMEGA.encode("w", None, 1.234), Ok(123));
        assert_eq!(OMEGA.encode("w", None, -1.235).unwrap(), -124);
        // 0.0005 N·m · 1000 rounds (in f32) to exactly 0.5 counts → 1, half away from zero.
        assert_eq!(TAU.encode("t", None, 0.0005), Ok(1));
        assert_eq!(TAU.encode("t", None, -2.5), Ok(-2500));
        // π rad → 31415.93 → 31416.
        assert_eq!(ANGLE.encode("a", None, core::f32::consts::PI), Ok(31416));
        assert_eq!(OMEGA.decode(-12345), -123.45);
        assert_eq!(TAU.decode(1), 0.001);
    }

    #[test]
    fn range_edges() {
        assert_eq!(OMEGA.encode("w", None, 327.67), Ok(32767));
        assert_eq!(OMEGA.encode("w", None, -327.674), Ok(-32767));
        let e = OMEGA.encode("w", Some(2), 327.68).unwrap_err();
        assert_eq!(e.kind, EncodeErrorKind::OutOfRange);
        assert_eq!(e.field, "w");
        assert_eq!(e.index, Some(2));
        // −327.68 would be count −32768, which is reserved.
        assert_eq!(
            OMEGA.encode("w", None, -327.68).unwrap_err().kind,
            EncodeErrorKind::OutOfRange
        );
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(
                ANGLE.encode("a", None, bad).unwrap_err().kind,
                EncodeErrorKind::NonFinite
            );
        }
    }

    #[test]
    fn saturate_lands_in_range() {
        assert_eq!(OMEGA.encode("w", None, OMEGA.saturate(1e9)), Ok(32767));
        assert_eq!(OMEGA.encode("w", None, OMEGA.saturate(-1e9)), Ok(-32767));
        assert_eq!(TAU.saturate(f32::NAN), 0.0);
        assert_eq!(ANGLE.saturate(f32::NEG_INFINITY), -ANGLE.max_value());
    }
}

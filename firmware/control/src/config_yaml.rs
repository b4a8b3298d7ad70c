//! Hand-written `Deserialize` of [`PidConfig`] and of the laws that embed one (`leg_pid_ff`,
//! `pose_pid`, `computed_torque`).
//!
//! In YAML a law's PID keys ([`PID_KEYS`]) sit at the law's own level next to its own keys, so
//! the law's struct holds `pid: PidConfig`. serde's `flatten` would map that, but it does not
//! combine with `deny_unknown_fields`. Each visitor here sends the PID keys to one shared
//! [`PidKeys`] collector (defaults in one place) and the law's own keys to its fields, and refuses
//! any other key with `unknown field `x`, expected one of …` listing all the law's keys.

use crate::actuator::ActuatorModel;
use crate::computed_torque::{self, ComputedTorqueConfig};
use crate::kinematics::Geometry;
use crate::leg_pid_ff::{self, LegPidFfConfig};
use crate::open_loop::LegValues;
use crate::pid::{AntiWindup, DerivativeSource, PidConfig, PidForm, PID_KEYS};
use crate::pose_pid::{self, PosePidConfig};
use crate::LEG_COUNT;
use core::fmt;
use core::marker::PhantomData;
use serde::de::{self, DeserializeSeed, MapAccess, Visitor};
use serde::{Deserialize, Deserializer};

/// A mapping key that must be one of `keys`; yields the matching `&'static str`.
struct KeyIn(&'static [&'static str]);

impl<'de> DeserializeSeed<'de> for KeyIn {
    type Value = &'static str;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<Self::Value, D::Error> {
        deserializer.deserialize_identifier(self)
    }
}

impl<'de> Visitor<'de> for KeyIn {
    type Value = &'static str;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a field name")
    }

    fn visit_str<E: de::Error>(self, key: &str) -> Result<&'static str, E> {
        self.0
            .iter()
            .copied()
            .find(|known| *known == key)
            .ok_or_else(|| de::Error::unknown_field(key, self.0))
    }

    fn visit_bytes<E: de::Error>(self, key: &[u8]) -> Result<&'static str, E> {
        match core::str::from_utf8(key) {
            Ok(key) => self.visit_str(key),
            Err(_) => Err(de::Error::invalid_value(de::Unexpected::Bytes(key), &self)),
        }
    }
}

/// Reads the value of `key` into `slot`, refusing a second occurrence of the key.
fn fill<'de, T: Deserialize<'de>, A: MapAccess<'de>>(
    slot: &mut Option<T>,
    key: &'static str,
    map: &mut A,
) -> Result<(), A::Error> {
    if slot.is_some() {
        return Err(de::Error::duplicate_field(key));
    }
    *slot = Some(map.next_value()?);
    Ok(())
}

/// The PID keys of one mapping, collected while the law's visitor walks it.
struct PidKeys<G> {
    kp: Option<G>,
    ki: Option<G>,
    kd: Option<G>,
    period_s: Option<f32>,
    form: Option<PidForm>,
    anti_windup: Option<AntiWindup>,
    derivative: Option<DerivativeSource>,
    derivative_filter_tau_s: Option<f32>,
    output_limit_v: Option<f32>,
}

impl<'de, G: Deserialize<'de>> PidKeys<G> {
    fn new() -> Self {
        PidKeys {
            kp: None,
            ki: None,
            kd: None,
            period_s: None,
            form: None,
            anti_windup: None,
            derivative: None,
            derivative_filter_tau_s: None,
            output_limit_v: None,
        }
    }

    /// Reads the value of `key` when it is a PID key; `false` (nothing read) otherwise.
    fn take<A: MapAccess<'de>>(
        &mut self,
        key: &'static str,
        map: &mut A,
    ) -> Result<bool, A::Error> {
        match key {
            "kp" => fill(&mut self.kp, key, map)?,
            "ki" => fill(&mut self.ki, key, map)?,
            "kd" => fill(&mut self.kd, key, map)?,
            "period_s" => fill(&mut self.period_s, key, map)?,
            "form" => fill(&mut self.form, key, map)?,
            "anti_windup" => fill(&mut self.anti_windup, key, map)?,
            "derivative" => fill(&mut self.derivative, key, map)?,
            "derivative_filter_tau_s" => fill(&mut self.derivative_filter_tau_s, key, map)?,
            "output_limit_v" => fill(&mut self.output_limit_v, key, map)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// The PID block: the gains and the period are required, the rest defaults to
    /// [`PidConfig::new`]'s choices.
    fn finish<E: de::Error>(self) -> Result<PidConfig<G>, E> {
        let mut pid = PidConfig::with_gains(
            self.kp.ok_or_else(|| E::missing_field("kp"))?,
            self.ki.ok_or_else(|| E::missing_field("ki"))?,
            self.kd.ok_or_else(|| E::missing_field("kd"))?,
            self.period_s.ok_or_else(|| E::missing_field("period_s"))?,
        );
        if let Some(form) = self.form {
            pid.form = form;
        }
        if let Some(anti_windup) = self.anti_windup {
            pid.anti_windup = anti_windup;
        }
        if let Some(derivative) = self.derivative {
            pid.derivative = derivative;
        }
        if let Some(tau_s) = self.derivative_filter_tau_s {
            pid.derivative_filter_tau_s = tau_s;
        }
        if let Some(limit_v) = self.output_limit_v {
            pid.output_limit_v = limit_v;
        }
        Ok(pid)
    }
}

/// Visitor of a plain PID mapping (`kind: pid`, gains of type `G`).
struct PidVisitor<G>(PhantomData<G>);

impl<'de, G: Deserialize<'de>> Visitor<'de> for PidVisitor<G> {
    type Value = PidConfig<G>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a PID configuration (kp, ki, kd, period_s, …)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut pid = PidKeys::new();
        while let Some(key) = map.next_key_seed(KeyIn(&PID_KEYS))? {
            pid.take(key, &mut map)?;
        }
        pid.finish()
    }
}

impl<'de, G: Deserialize<'de>> Deserialize<'de> for PidConfig<G> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_struct("PidConfig", &PID_KEYS, PidVisitor(PhantomData))
    }
}

struct LegPidFfVisitor;

impl<'de> Visitor<'de> for LegPidFfVisitor {
    type Value = LegPidFfConfig;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a leg_pid_ff configuration (the PID keys plus the feed-forward)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut pid = PidKeys::new();
        let mut back_emf_v_s_per_m = None;
        let mut rate_filter_hz = None;
        let mut hold_v = None;
        while let Some(key) = map.next_key_seed(KeyIn(&leg_pid_ff::KEYS))? {
            if pid.take(key, &mut map)? {
                continue;
            }
            match key {
                "back_emf_v_s_per_m" => fill(&mut back_emf_v_s_per_m, key, &mut map)?,
                "rate_filter_hz" => fill(&mut rate_filter_hz, key, &mut map)?,
                "hold_v" => fill(&mut hold_v, key, &mut map)?,
                _ => unreachable!("`{key}` is in leg_pid_ff::KEYS but has no field"),
            }
        }
        let mut config = LegPidFfConfig::from_pid(&pid.finish()?);
        if let Some(gain) = back_emf_v_s_per_m {
            config.back_emf_v_s_per_m = gain;
        }
        if let Some(hz) = rate_filter_hz {
            config.rate_filter_hz = hz;
        }
        config.hold_v = hold_v.unwrap_or(LegValues([0.0; LEG_COUNT]));
        Ok(config)
    }
}

impl<'de> Deserialize<'de> for LegPidFfConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_struct("LegPidFfConfig", &leg_pid_ff::KEYS, LegPidFfVisitor)
    }
}

struct PosePidVisitor;

impl<'de> Visitor<'de> for PosePidVisitor {
    type Value = PosePidConfig;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a pose_pid configuration (the PID keys plus an optional geometry)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut pid = PidKeys::<LegValues>::new();
        let mut geometry = None;
        while let Some(key) = map.next_key_seed(KeyIn(&pose_pid::KEYS))? {
            if pid.take(key, &mut map)? {
                continue;
            }
            match key {
                "geometry" => fill(&mut geometry, key, &mut map)?,
                _ => unreachable!("`{key}` is in pose_pid::KEYS but has no field"),
            }
        }
        Ok(PosePidConfig {
            pid: pid.finish()?,
            geometry: geometry.unwrap_or_default(),
        })
    }
}

impl<'de> Deserialize<'de> for PosePidConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_struct("PosePidConfig", &pose_pid::KEYS, PosePidVisitor)
    }
}

struct ComputedTorqueVisitor;

impl<'de> Visitor<'de> for ComputedTorqueVisitor {
    type Value = ComputedTorqueConfig;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a computed_torque configuration (the PID keys plus the model)")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let mut pid = PidKeys::new();
        let mut actuator: Option<ActuatorModel> = None;
        let mut payload_mass_kg = None;
        let mut platform_inertia_kg_m2 = None;
        let mut gravity_m_s2 = None;
        let mut rate_filter_hz = None;
        let mut geometry: Option<Geometry> = None;
        while let Some(key) = map.next_key_seed(KeyIn(&computed_torque::KEYS))? {
            if pid.take(key, &mut map)? {
                continue;
            }
            match key {
                "actuator" => fill(&mut actuator, key, &mut map)?,
                "payload_mass_kg" => fill(&mut payload_mass_kg, key, &mut map)?,
                "platform_inertia_kg_m2" => fill(&mut platform_inertia_kg_m2, key, &mut map)?,
                "gravity_m_s2" => fill(&mut gravity_m_s2, key, &mut map)?,
                "rate_filter_hz" => fill(&mut rate_filter_hz, key, &mut map)?,
                "geometry" => fill(&mut geometry, key, &mut map)?,
                _ => unreachable!("`{key}` is in computed_torque::KEYS but has no field"),
            }
        }
        let defaults = ComputedTorqueConfig::from_pid(&pid.finish()?);
        Ok(ComputedTorqueConfig {
            actuator: actuator.unwrap_or(defaults.actuator),
            payload_mass_kg: payload_mass_kg.unwrap_or(defaults.payload_mass_kg),
            platform_inertia_kg_m2: platform_inertia_kg_m2
                .unwrap_or(defaults.platform_inertia_kg_m2),
            gravity_m_s2: gravity_m_s2.unwrap_or(defaults.gravity_m_s2),
            rate_filter_hz: rate_filter_hz.unwrap_or(defaults.rate_filter_hz),
            geometry: geometry.unwrap_or(defaults.geometry),
            ..defaults
        })
    }
}

impl<'de> Deserialize<'de> for ComputedTorqueConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_struct(
            "ComputedTorqueConfig",
            &computed_torque::KEYS,
            ComputedTorqueVisitor,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every law lists the PID keys first, then its own: what the visitors rely on to send each
    /// key to the right place, and what the "expected one of" message shows.
    #[test]
    fn each_law_lists_the_pid_keys_first() {
        for keys in [
            &leg_pid_ff::KEYS[..],
            &pose_pid::KEYS[..],
            &computed_torque::KEYS[..],
        ] {
            assert_eq!(&keys[..PID_KEYS.len()], &PID_KEYS[..]);
            for (i, key) in keys.iter().enumerate() {
                assert!(!keys[i + 1..].contains(key), "`{key}` listed twice");
            }
        }
    }
}

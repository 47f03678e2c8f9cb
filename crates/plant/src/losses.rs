//! Loss physics of the demo car's automatic gearbox, final drive and oil pump.
//!
//! These are the plant's own laws (nothing here comes from the DVM's tables; the DVM's tables
//! are measured from these laws by the simulated rig in [`crate::rig`]). Every loss is a
//! positive number of N·m that opposes forward rotation, in driving and in coasting alike.
//! The viscosity enters through `r = ν(θ)/ν(80 °C)` of [`crate::oil`], each term raised to
//! its own exponent. All coefficients are stated at 80 °C.
//!
//! # Gearbox spin (load-independent) loss, at the gearbox input
//!
//! `L_spin = L_seal + L_churn + Σ_open clutches D(f_k·ω)` with `ω = |ω_in|`:
//!
//! - seals and the Coulomb part of the bearings: `c_seal·r^0.25·tanh(ω/ω_c)`, 1.3 N·m at
//!   80 °C, ω_c = 5 rad/s (the tanh only makes the law pass smoothly through 0);
//! - churning, splash, windage and viscous bearing drag: `c_churn·r^0.5·(ω/ω_ref)^1.5`,
//!   4.0 N·m at ω_ref = 7000 rpm. The speed exponent 1.5 is chosen between the laminar (∝ ω)
//!   and the windage (∝ ω²) limits; the viscosity exponent 0.5 between Changenet's churning
//!   correlations (≈ ν^0.2) and Palmgren's load-free bearing torque (∝ ν^(2/3), ISO/TR 14179);
//! - the drag `D` of the two shift elements that are open in each gear (the 5-element,
//!   4-planetary-set layout of current 8-speed automatics: three elements closed, two open in
//!   every gear), each at its slip speed. Simplification: a slip speed is a fixed per-gear
//!   factor × ω_in ([`GearboxLossParams::open_clutch_slip_factors`], 0.5–1.0, chosen, not a
//!   kinematic analysis of one gear train; in the direct 6th gear the whole set turns at ω_in,
//!   so both open brakes slip at ω_in).
//!
//! Open wet clutch pack drag `D(Δω)`: laminar Couette shear of the oil film in each of the
//! pack's `z` friction interfaces, `c_lam = z·ρ·ν·π(r_o⁴ − r_i⁴)/(2h)` [N·m·s/rad], saturating
//! at high slip where the film breaks up and the gap aerates:
//! `D = D_sat·tanh(c_lam·Δω/D_sat)`, `D_sat = 1.1 N·m·r^0.4` (chosen: the plateau of measured
//! drag curves, ~1 N·m per pack warm, rising less than ν when cold because the film breaks up
//! sooner). The pack: z = 8, r_o = 85 mm, r_i = 70 mm, h = 0.25 mm, ρ = 830 kg/m³, so
//! c_lam = 0.0108 N·m·s/rad at 80 °C.
//!
//! Totals at 80 °C over the gears: 2.0–2.4 N·m at 500 rpm, 2.6–3.2 at 1000, 3.7–4.0 at 2000,
//! 5.2 at 4000 and 7.5 N·m at 7000 rpm (the 3–8 N·m of an 8-speed automatic). At 20 °C
//! ×2.2–3.1 (most at low speed, where the laminar clutch drag ∝ ν dominates), at 120 °C
//! ×0.66–0.74.
//!
//! # Gearbox mesh (load-dependent) loss, at the gearbox input
//!
//! With the smooth magnitude `s(τ) = √(τ² + ε²) − ε` (ε = 2 N·m, so the law is C¹ and 0 at 0):
//!
//! `L_mesh = f_v(ω)·r^−0.05·[k_g·s(τ) + c_g·τ_k·tanh(s(τ)/τ_k)]`,
//!
//! so the efficiency `η = 1 − L/τ` is `1 − k_g − c_g` at light load and rises towards
//! `η_max = 1 − k_g` near full load (τ_k = 50 N·m): the shape of supplier efficiency maps
//! measured at constant speed, which fall at part load where mixed friction and the bearing
//! preload weigh more. Drive `k_g` = 3.5, 3.0, 2.5, 2.2, 2.0, 1.2, 2.0, 2.3 % for gears 1–8
//! (6th is direct: the torque passes the sets without meshing), `c_g` = 2.5 % (6th: 1.0 %);
//! at 350 N·m this is η = 96.1 % (1st) … 97.1 % (3rd) … 98.7 % (6th). Coast: both shares
//! × 1.2 (chosen: the coast flanks carry the load with less favourable contact). The low-speed
//! factor `f_v = 1 + 0.25·exp(−ω/50 rad/s)` is the mixed friction of slow meshes; `r^−0.05`
//! is Schlenk's viscosity exponent of the mesh friction coefficient (Naunheimer et al.,
//! "Automotive Transmissions", mesh losses). The largest slope `|∂L/∂τ|` is
//! `1.25·1.07·1.2·(k_g + c_g) < 0.1`, inside the 0.15 the driveline's fixed-point iteration
//! needs.
//!
//! # Final drive
//!
//! The same two-share law on the output torque referred to the input, `x = τ_out/i`:
//! `L_fd = r^−0.05·[k·s(x) + c·x_k·tanh(s(x)/x_k)] + spin`, k = 2.8 %, c = 2.0 %, x_k = 30 N·m
//! (η ≈ 97 % at 500 N·m input, the demo car's nominal 0.97), coast × 1.2; spin
//! `0.3 N·m·r^0.25·tanh(ω/5) + 0.8 N·m·r^0.5·(ω/ω_ref)^1.5`.
//!
//! # Oil pump
//!
//! Line pressure: `p = min(p_0 + S·φ·s(τ)/C, p_max)`: the most loaded closed element carries
//! up to φ = 1.5 × the input torque (reaction), held with margin S = 1.3 by a clutch of capacity
//! C = μ·A·r_m·z = 0.12·0.0114 m²·0.078 m·8 = 8.5·10⁻⁴ N·m/Pa; base p_0 = 6 bar (return springs,
//! lubrication, converter feed), cap p_max = 20 bar (the pressure regulator). So 14 bar at
//! 350 N·m, the cap from ≈ 610 N·m.
//! Pump torque: `tanh(ω/1 rad/s)·[p·V/(2π·η_m) + r^0.5·(0.3 N·m + 0.8 N·m·ω/ω_ref)]`,
//! V = 14 cm³/rev (a gear/vane pump of an 8-speed), η_m = 0.85: ≈ 2.0 N·m at idle without load,
//! ≈ 5.7 N·m at 7000 rpm and 500 N·m (2–6 N·m).

use crate::math::{exp, hypot, pow, tanh};
use crate::oil::viscosity_ratio;
use crate::{PlantError, check, rpm_to_rad_s};
use std::f64::consts::PI;

/// The number of forward gears.
pub const GEARS: usize = 8;

/// Reference speed of the speed-dependent terms: 7000 rpm [rad/s].
pub fn reference_speed_rad_s() -> f64 {
    rpm_to_rad_s(7000.0)
}

/// The smooth magnitude `√(x² + ε²) − ε`: 0 and flat at 0, `|x| − ε` far from it.
pub(crate) fn smooth_abs(x: f64, epsilon: f64) -> f64 {
    hypot(x, epsilon) - epsilon
}

/// The load-dependent two-share law `k·s(τ) + c·τ_k·tanh(s(τ)/τ_k)`.
fn two_share_loss_nm(torque_nm: f64, share: f64, light_share: f64, knee_nm: f64) -> f64 {
    let s = smooth_abs(torque_nm, MESH_SMOOTHING_NM);
    share * s + light_share * knee_nm * tanh(s / knee_nm)
}

/// ε of the smooth magnitude of the load-dependent laws [N·m].
pub const MESH_SMOOTHING_NM: f64 = 2.0;

/// The gearbox's loss parameters (Default = the demo car; the laws are in the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GearboxLossParams {
    /// Seal + bearing Coulomb drag at 80 °C [N·m].
    pub seal_drag_nm: f64,
    /// Speed scale of the seal drag's tanh [rad/s].
    pub seal_speed_rad_s: f64,
    /// Churning + viscous drag at 7000 rpm and 80 °C [N·m].
    pub churning_drag_nm: f64,
    /// Open clutch packs' slip speed over ω_in, two per gear 1–8.
    pub open_clutch_slip_factors: [[f64; 2]; GEARS],
    /// Friction interfaces per open pack.
    pub clutch_interfaces: f64,
    /// Friction face outer and inner radius [m].
    pub clutch_outer_radius_m: f64,
    pub clutch_inner_radius_m: f64,
    /// Oil gap per interface of an open pack [m].
    pub clutch_gap_m: f64,
    /// Oil density [kg/m³].
    pub oil_density_kg_m3: f64,
    /// Saturated drag per open pack at 80 °C [N·m].
    pub clutch_saturation_drag_nm: f64,
    /// Mesh loss share at full load (1 − η_max), drive, gears 1–8.
    pub mesh_share: [f64; GEARS],
    /// Extra mesh loss share at light load, drive, gears 1–8.
    pub mesh_light_share: [f64; GEARS],
    /// Torque scale over which the light-load share fades [N·m].
    pub mesh_knee_nm: f64,
    /// Coast shares over drive shares.
    pub coast_share_ratio: f64,
    /// Mixed-friction rise of the mesh loss at standstill (f_v(0) − 1).
    pub mesh_low_speed_rise: f64,
    /// Speed scale of the mixed-friction rise [rad/s].
    pub mesh_low_speed_rad_s: f64,
}

impl Default for GearboxLossParams {
    fn default() -> Self {
        Self {
            seal_drag_nm: 1.3,
            seal_speed_rad_s: 5.0,
            churning_drag_nm: 4.0,
            open_clutch_slip_factors: [
                [1.0, 0.6],
                [0.8, 0.5],
                [0.6, 0.7],
                [0.7, 0.5],
                [0.6, 0.5],
                [1.0, 1.0],
                [0.5, 0.8],
                [0.9, 0.6],
            ],
            clutch_interfaces: 8.0,
            clutch_outer_radius_m: 0.085,
            clutch_inner_radius_m: 0.070,
            clutch_gap_m: 0.25e-3,
            oil_density_kg_m3: 830.0,
            clutch_saturation_drag_nm: 1.1,
            mesh_share: [0.035, 0.030, 0.025, 0.022, 0.020, 0.012, 0.020, 0.023],
            mesh_light_share: [0.025, 0.025, 0.025, 0.025, 0.025, 0.010, 0.025, 0.025],
            mesh_knee_nm: 50.0,
            coast_share_ratio: 1.2,
            mesh_low_speed_rise: 0.25,
            mesh_low_speed_rad_s: 50.0,
        }
    }
}

/// The index 0..8 of gear 1..=8, or `None`.
fn gear_index(gear: usize) -> Option<usize> {
    (1..=GEARS).contains(&gear).then(|| gear - 1)
}

impl GearboxLossParams {
    /// Checks every parameter (finite; positive where a scale; shares below 0.1 so the mesh
    /// law keeps its slope bound).
    pub fn validate(&self) -> Result<(), PlantError> {
        let positive = |v: f64| v > 0.0;
        let non_negative = |v: f64| v >= 0.0;
        check("seal_drag_nm", self.seal_drag_nm, "≥ 0", non_negative)?;
        check("seal_speed_rad_s", self.seal_speed_rad_s, "> 0", positive)?;
        check(
            "churning_drag_nm",
            self.churning_drag_nm,
            "≥ 0",
            non_negative,
        )?;
        for factor in self.open_clutch_slip_factors.iter().flatten() {
            check("open_clutch_slip_factors", *factor, "≥ 0", non_negative)?;
        }
        check(
            "clutch_interfaces",
            self.clutch_interfaces,
            "≥ 0",
            non_negative,
        )?;
        check("clutch_gap_m", self.clutch_gap_m, "> 0", positive)?;
        check(
            "clutch_inner_radius_m",
            self.clutch_inner_radius_m,
            "> 0",
            positive,
        )?;
        let inner = self.clutch_inner_radius_m;
        check(
            "clutch_outer_radius_m",
            self.clutch_outer_radius_m,
            "> inner radius",
            |v| v > inner,
        )?;
        check("oil_density_kg_m3", self.oil_density_kg_m3, "> 0", positive)?;
        check(
            "clutch_saturation_drag_nm",
            self.clutch_saturation_drag_nm,
            "> 0",
            positive,
        )?;
        for share in self.mesh_share.iter().chain(&self.mesh_light_share) {
            check("mesh_share", *share, "0 ≤ share < 0.1", |v| {
                (0.0..0.1).contains(&v)
            })?;
        }
        check("mesh_knee_nm", self.mesh_knee_nm, "> 0", positive)?;
        check(
            "coast_share_ratio",
            self.coast_share_ratio,
            "0 < ratio ≤ 1.5",
            |v| v > 0.0 && v <= 1.5,
        )?;
        check(
            "mesh_low_speed_rise",
            self.mesh_low_speed_rise,
            "0 ≤ rise ≤ 0.5",
            |v| (0.0..=0.5).contains(&v),
        )?;
        check(
            "mesh_low_speed_rad_s",
            self.mesh_low_speed_rad_s,
            "> 0",
            positive,
        )
    }

    /// Load-independent drag at the gearbox input [N·m], ≥ 0, in gear 1..=8 at input speed
    /// ω_in: seals + churning + the two open clutch packs at their slip speeds (module doc).
    /// Depends on |ω_in|; 0 at ω_in = 0 and smooth. A gear outside 1..=8 gives NaN.
    pub fn spin_loss_nm(&self, gear: usize, input_speed_rad_s: f64, oil_temperature_k: f64) -> f64 {
        let Some(index) = gear_index(gear) else {
            return f64::NAN;
        };
        let speed = input_speed_rad_s.abs();
        let r = viscosity_ratio(oil_temperature_k);
        let seal = self.seal_drag_nm * pow(r, 0.25) * tanh(speed / self.seal_speed_rad_s);
        let churn = self.churning_drag_nm * r.sqrt() * pow(speed / reference_speed_rad_s(), 1.5);
        let clutches: f64 = self.open_clutch_slip_factors[index]
            .iter()
            .map(|factor| self.clutch_drag_nm(factor * speed, oil_temperature_k))
            .sum();
        seal + churn + clutches
    }

    /// Load-dependent (mesh + bearing load) loss at the input [N·m], ≥ 0, for input torque
    /// τ_in of either sign: the two-share law of the module doc with the drive shares of the
    /// gear for τ_in ≥ 0 and the coast shares for τ_in < 0. C¹ in τ_in, 0 at τ_in = 0,
    /// `|∂L/∂τ_in| < 0.1`. A gear outside 1..=8 gives NaN.
    pub fn mesh_loss_nm(
        &self,
        gear: usize,
        input_torque_nm: f64,
        input_speed_rad_s: f64,
        oil_temperature_k: f64,
    ) -> f64 {
        let Some(index) = gear_index(gear) else {
            return f64::NAN;
        };
        let direction = if input_torque_nm >= 0.0 {
            1.0
        } else {
            self.coast_share_ratio
        };
        let low_speed = 1.0
            + self.mesh_low_speed_rise * exp(-input_speed_rad_s.abs() / self.mesh_low_speed_rad_s);
        let viscosity = pow(viscosity_ratio(oil_temperature_k), -0.05);
        let law = two_share_loss_nm(
            input_torque_nm,
            direction * self.mesh_share[index],
            direction * self.mesh_light_share[index],
            self.mesh_knee_nm,
        );
        low_speed * viscosity * law
    }

    /// The whole gearbox loss at the input [N·m], ≥ 0: spin + mesh loss (what the rig
    /// measures into the DVM's gearbox loss table).
    pub fn loss_nm(
        &self,
        gear: usize,
        input_torque_nm: f64,
        input_speed_rad_s: f64,
        oil_temperature_k: f64,
    ) -> f64 {
        self.spin_loss_nm(gear, input_speed_rad_s, oil_temperature_k)
            + self.mesh_loss_nm(gear, input_torque_nm, input_speed_rad_s, oil_temperature_k)
    }

    /// Laminar drag slope of one open pack `z·ρ·ν·π(r_o⁴ − r_i⁴)/(2h)` [N·m·s/rad].
    pub fn clutch_laminar_slope_nm_s(&self, oil_temperature_k: f64) -> f64 {
        let nu_m2_s = crate::oil::kinematic_viscosity_mm2_s(oil_temperature_k) * 1e-6;
        let face = PI * (self.clutch_outer_radius_m.powi(4) - self.clutch_inner_radius_m.powi(4));
        self.clutch_interfaces * self.oil_density_kg_m3 * nu_m2_s * face / (2.0 * self.clutch_gap_m)
    }

    /// Drag torque of one open wet clutch pack [N·m] at slip speed Δω, with the sign of Δω
    /// (the caller subtracts it): laminar shear `c_lam·Δω` saturating at `D_sat(θ)`,
    /// `D_sat·tanh(c_lam·Δω/D_sat)` (module doc).
    pub fn clutch_drag_nm(&self, slip_speed_rad_s: f64, oil_temperature_k: f64) -> f64 {
        let saturation =
            self.clutch_saturation_drag_nm * pow(viscosity_ratio(oil_temperature_k), 0.4);
        let slope = self.clutch_laminar_slope_nm_s(oil_temperature_k);
        saturation * tanh(slope * slip_speed_rad_s / saturation)
    }
}

/// The final drive's loss parameters (Default = the demo car; the law is in the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FinalDriveParams {
    /// Final drive ratio.
    pub ratio: f64,
    /// Loss share at full load (1/η_max − 1 on the input-referred output torque).
    pub share: f64,
    /// Extra share at light load.
    pub light_share: f64,
    /// Input-referred torque scale over which the light-load share fades [N·m].
    pub knee_nm: f64,
    /// Coast shares over drive shares.
    pub coast_share_ratio: f64,
    /// Seal + bearing Coulomb drag at 80 °C [N·m].
    pub seal_drag_nm: f64,
    /// Churning drag at 7000 rpm input and 80 °C [N·m].
    pub churning_drag_nm: f64,
}

impl Default for FinalDriveParams {
    fn default() -> Self {
        Self {
            ratio: crate::vehicle_data::FINAL_DRIVE_RATIO,
            share: 0.028,
            light_share: 0.020,
            knee_nm: 30.0,
            coast_share_ratio: 1.2,
            seal_drag_nm: 0.3,
            churning_drag_nm: 0.8,
        }
    }
}

impl FinalDriveParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PlantError> {
        check("ratio", self.ratio, "> 0", |v| v > 0.0)?;
        check("share", self.share, "0 ≤ share < 0.1", |v| {
            (0.0..0.1).contains(&v)
        })?;
        check("light_share", self.light_share, "0 ≤ share < 0.1", |v| {
            (0.0..0.1).contains(&v)
        })?;
        check("knee_nm", self.knee_nm, "> 0", |v| v > 0.0)?;
        check(
            "coast_share_ratio",
            self.coast_share_ratio,
            "0 < ratio ≤ 1.5",
            |v| v > 0.0 && v <= 1.5,
        )?;
        check("seal_drag_nm", self.seal_drag_nm, "≥ 0", |v| v >= 0.0)?;
        check("churning_drag_nm", self.churning_drag_nm, "≥ 0", |v| {
            v >= 0.0
        })
    }

    /// Final-drive loss referred to its input [N·m], ≥ 0, given the torque at its output (the
    /// half-shafts' sum, either sign), the input speed and the oil temperature: the two-share
    /// law on `τ_out/i` (drive or coast shares) plus the spin part (module doc). C¹, 0 at
    /// zero torque and speed.
    pub fn loss_nm(
        &self,
        output_torque_nm: f64,
        input_speed_rad_s: f64,
        oil_temperature_k: f64,
    ) -> f64 {
        let referred_nm = output_torque_nm / self.ratio;
        let direction = if referred_nm >= 0.0 {
            1.0
        } else {
            self.coast_share_ratio
        };
        let r = viscosity_ratio(oil_temperature_k);
        let load = pow(r, -0.05)
            * two_share_loss_nm(
                referred_nm,
                direction * self.share,
                direction * self.light_share,
                self.knee_nm,
            );
        let speed = input_speed_rad_s.abs();
        let spin = self.seal_drag_nm * pow(r, 0.25) * tanh(speed / 5.0)
            + self.churning_drag_nm * r.sqrt() * pow(speed / reference_speed_rad_s(), 1.5);
        load + spin
    }
}

/// The oil pump's and the line pressure control's parameters (Default = the demo car).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OilPumpParams {
    /// Pump displacement per revolution [m³].
    pub displacement_m3: f64,
    /// Pump mechanical efficiency.
    pub mechanical_efficiency: f64,
    /// Base line pressure [Pa].
    pub base_pressure_pa: f64,
    /// Maximum line pressure [Pa].
    pub max_pressure_pa: f64,
    /// Torque capacity of the most loaded clutch per pressure [N·m/Pa].
    pub clutch_capacity_nm_per_pa: f64,
    /// Reaction torque of the most loaded element over the input torque.
    pub element_torque_share: f64,
    /// Holding margin of the clutch capacity.
    pub holding_margin: f64,
    /// Viscous drag at standstill speed and 80 °C [N·m].
    pub drag_nm: f64,
    /// Additional viscous drag at 7000 rpm and 80 °C [N·m].
    pub drag_at_reference_speed_nm: f64,
}

impl Default for OilPumpParams {
    fn default() -> Self {
        Self {
            displacement_m3: 14e-6,
            mechanical_efficiency: 0.85,
            base_pressure_pa: 6e5,
            max_pressure_pa: 20e5,
            clutch_capacity_nm_per_pa: 0.12 * 0.0114 * 0.078 * 8.0,
            element_torque_share: 1.5,
            holding_margin: 1.3,
            drag_nm: 0.3,
            drag_at_reference_speed_nm: 0.8,
        }
    }
}

impl OilPumpParams {
    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), PlantError> {
        let positive = |v: f64| v > 0.0;
        check("displacement_m3", self.displacement_m3, "> 0", positive)?;
        check(
            "mechanical_efficiency",
            self.mechanical_efficiency,
            "0 < η ≤ 1",
            |v| v > 0.0 && v <= 1.0,
        )?;
        check("base_pressure_pa", self.base_pressure_pa, "≥ 0", |v| {
            v >= 0.0
        })?;
        let base = self.base_pressure_pa;
        check(
            "max_pressure_pa",
            self.max_pressure_pa,
            "≥ base pressure",
            |v| v >= base,
        )?;
        check(
            "clutch_capacity_nm_per_pa",
            self.clutch_capacity_nm_per_pa,
            "> 0",
            positive,
        )?;
        check(
            "element_torque_share",
            self.element_torque_share,
            "> 0",
            positive,
        )?;
        check("holding_margin", self.holding_margin, "≥ 1", |v| v >= 1.0)?;
        check("drag_nm", self.drag_nm, "≥ 0", |v| v >= 0.0)?;
        check(
            "drag_at_reference_speed_nm",
            self.drag_at_reference_speed_nm,
            "≥ 0",
            |v| v >= 0.0,
        )
    }

    /// Line pressure [Pa] the hydraulic control sets for a torque demand at the gearbox input:
    /// `min(p_0 + S·φ·s(τ)/C, p_max)`, the most loaded clutch holding its reaction torque with
    /// margin (module doc); either sign of τ.
    pub fn line_pressure_pa(&self, input_torque_nm: f64) -> f64 {
        let holding = self.holding_margin
            * self.element_torque_share
            * smooth_abs(input_torque_nm, MESH_SMOOTHING_NM)
            / self.clutch_capacity_nm_per_pa;
        (self.base_pressure_pa + holding).min(self.max_pressure_pa)
    }

    /// Pump drive torque [N·m], ≥ 0, at engine speed ω and line pressure p:
    /// `tanh(|ω|/1 rad/s)·[p·V/(2π·η_m) + r^0.5·(drag + drag_ref·|ω|/ω_ref)]` (module doc).
    pub fn torque_nm(
        &self,
        engine_speed_rad_s: f64,
        line_pressure_pa: f64,
        oil_temperature_k: f64,
    ) -> f64 {
        let speed = engine_speed_rad_s.abs();
        let hydraulic = line_pressure_pa.max(0.0) * self.displacement_m3
            / (2.0 * PI * self.mechanical_efficiency);
        let drag = viscosity_ratio(oil_temperature_k).sqrt()
            * (self.drag_nm + self.drag_at_reference_speed_nm * speed / reference_speed_rad_s());
        tanh(speed) * (hydraulic + drag)
    }
}

#[cfg(test)]
mod tests;

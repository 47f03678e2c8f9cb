//! Placeholder loss and converter laws with the physics modules' API (replaced at merge).
#![allow(dead_code)]

fn visc(t: f64) -> f64 {
    30.0 * (-(t - 313.15) / 35.0).exp()
}

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct GearboxLossParams;
impl GearboxLossParams {
    pub fn spin_loss_nm(&self, gear: usize, w: f64, t: f64) -> f64 {
        let w = w.abs();
        (1.0 + 0.1 * gear as f64 + 0.006 * w) * (visc(t) / 10.0).powf(0.4) * (w / 1.0).tanh()
    }
    pub fn mesh_loss_nm(&self, _gear: usize, tau: f64, _w: f64, _t: f64) -> f64 {
        0.02 * (tau * tau + 25.0).sqrt() - 0.1
    }
    pub fn clutch_drag_nm(&self, slip: f64, t: f64) -> f64 {
        0.01 * visc(t) * slip.tanh() * 5.0
    }
}
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FinalDriveParams;
impl FinalDriveParams {
    pub fn loss_nm(&self, out: f64, w: f64, _t: f64) -> f64 {
        (0.03 * (out * out + 100.0).sqrt() / 3.075 + 0.5) * w.abs().tanh()
    }
}
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct OilPumpParams;
impl OilPumpParams {
    pub fn line_pressure_pa(&self, tau: f64) -> f64 {
        (4e5 + 4e3 * tau.abs()).min(2e6)
    }
    pub fn torque_nm(&self, w: f64, p: f64, t: f64) -> f64 {
        (p * 12e-6 / (2.0 * std::f64::consts::PI * 0.85) + 0.05 * visc(t) * 0.02) * w.abs().tanh()
    }
}
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ConverterParams;
impl ConverterParams {
    pub fn k_factor(&self, sr: f64) -> f64 {
        12.5 + 10.0 * sr.clamp(0.0, 0.9)
    }
    pub fn torque_ratio(&self, sr: f64) -> f64 {
        if sr < 0.87 {
            2.1 - 1.1 * sr / 0.87
        } else {
            1.0
        }
    }
    pub fn torques_nm(&self, wp: f64, wt: f64) -> (f64, f64) {
        let c = |sr: f64| -> f64 {
            // capacity coefficient 1/K² going to 0 at SR = 1
            let k = self.k_factor(sr);
            (1.0 / (k * k)) * ((1.0 - sr) / 0.1).clamp(0.0, 1.0).powi(1).max(0.0)
        };
        if wp.abs() < 1e-9 && wt.abs() < 1e-9 {
            return (0.0, 0.0);
        }
        if wp >= wt {
            let sr = if wp > 0.0 { (wt / wp).max(0.0) } else { 0.0 };
            let tp = c(sr) * wp * wp;
            (tp, self.torque_ratio(sr) * tp)
        } else {
            let sr = if wt > 0.0 { (wp / wt).max(0.0) } else { 0.0 };
            let tp = -c(sr) * wt * wt;
            (tp, tp)
        }
    }
}

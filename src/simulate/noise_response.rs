//! The predicted RMS of what held white measurement noise adds to u2 and y
//! after the fault: the loop sampled at the noise step is x⁺ = Φ x + Γ n with
//! n white of variance σ², whose stationary covariance P solves the discrete
//! Lyapunov equation P = Φ P Φᵀ + σ² Γ Γᵀ; within a hold the state is
//! Φᵢ x + Γᵢ n, so a sample i steps into the hold has variance
//! c Φᵢ P Φᵢᵀ cᵀ + σ² (c Γᵢ + d)², averaged over the steps of a hold.

use crate::expm::expm;
use super::{Mode, System};
use crate::scenario::Scenario;
use nalgebra::DMatrix;

/// Most samples per noise value a prediction walks through (each a product of
/// two small matrices); a longer hold gets no prediction.
const MAX_PHASES: usize = 100_000;

/// (RMS of u2's noise share, of y's), or `None` when the faulted loop is not
/// stable (no stationary variance) or the iteration does not settle.
pub(super) fn predict(sys: &System, sc: &Scenario) -> Option<(f64, f64)> {
    let nz = sys.noise_state()?;
    let lti = sys.lti(Mode::FAULTED);
    // The loop's states and the noise: the references, holds and offsets do
    // not respond to the noise, and cancel from its share.
    let mut keep = sys.loop_states();
    let nx = keep.len();
    keep.push(nz);
    let n = keep.len();
    let m = DMatrix::from_fn(n, n, |i, j| lti.m[(keep[i], keep[j])]);
    let dt = sc.dt;
    let every = sc.noise_every();
    if every > MAX_PHASES {
        return None;
    }
    let step = expm(&m, dt);
    let hold = (0..every).fold(DMatrix::<f64>::identity(n, n), |e, _| &step * e);
    let e = hold;
    let phi = e.view((0, 0), (nx, nx)).into_owned();
    let gamma = e.view((0, nx), (nx, 1)).into_owned();
    let var = sc.noise_rms * sc.noise_rms;
    // Doubling (Smith): P = Σ Aᵏ Q Aᵀᵏ in log₂ steps; the term added is the
    // change, so a small change is convergence. Modes the noise does not reach
    // add nothing, however slow; an unstable mode it reaches never settles.
    let mut p = &gamma * gamma.transpose() * var;
    let mut a = phi;
    let mut settled = false;
    for _ in 0..64 {
        let next = &p + &a * &p * a.transpose();
        a = &a * &a;
        let change = (&next - &p).abs().max();
        p = next;
        if !p.iter().all(|v| v.is_finite()) {
            return None;
        }
        if change <= 1e-15 * p.abs().max() {
            settled = true;
            break;
        }
    }
    if !settled {
        return None; // not stable: the noise's share grows without bound
    }
    // Φᵢ, Γᵢ for i = 0..every, one step at a time, not stored.
    let rms = |sig: crate::ss::Sig| {
        let c = DMatrix::from_fn(1, nx, |_, j| lti.s[(sig.0, keep[j])]);
        let d = lti.s[(sig.0, nz)];
        let mut sum = 0.0;
        let mut ph = DMatrix::<f64>::identity(n, n);
        for _ in 0..every {
            let phi_i = ph.view((0, 0), (nx, nx));
            let gamma_i = ph.view((0, nx), (nx, 1));
            let cp = &c * phi_i;
            let state = (&cp * &p * cp.transpose())[(0, 0)];
            let direct = (&c * gamma_i)[(0, 0)] + d;
            sum += state + var * direct * direct;
            ph = &step * ph;
        }
        (sum / every as f64).max(0.0).sqrt()
    };
    Some((rms(sys.wires.u2), rms(sys.wires.y)))
}

//! Stepping the simulation.

use super::enums::SPUME_LOG_WARNING;
use super::status::SpumeStatus;
use super::{bool01, finish, with_sim_mut, SpumeSim};

/// Advances the simulation by dt seconds (CFL-limited substeps inside). dt must be finite, > 0 and
/// <= max_dt; otherwise nothing changes. A step that leaves a non-finite value or a water speed
/// above 100 cell_size / dt is undone and returns SPUME_ERR_NUMERICAL (the message names the
/// particle, its cell and position): the simulation is as before the call; step with a smaller dt.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_step(sim: *mut SpumeSim, dt: f32) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        let st = *s.sim.step(dt)?;
        s.generation += 1;
        if st.water.cfl_limited {
            s.emit_log(
                SPUME_LOG_WARNING,
                &format!(
                    "step ran at CFL {:.2} with max_substeps = {}: raise max_substeps or take smaller steps",
                    st.water.cfl, st.water.substeps
                ),
            );
        }
        if !st.water.pressure_converged {
            s.emit_log(
                SPUME_LOG_WARNING,
                &format!(
                    "pressure solve stopped at residual {:.1e} after {} iterations (max_pressure_iterations)",
                    st.water.pressure_residual, st.water.pressure_iterations
                ),
            );
        }
        Ok(())
    });
    finish(sim, r)
}

/// Turns the numerical guard on (1, the default) or off (0). Off, a step is neither copied nor
/// checked (no SPUME_ERR_NUMERICAL): it saves one copy of the particle state per step.
#[no_mangle]
pub unsafe extern "C" fn spume_sim_set_numerical_guard(
    sim: *mut SpumeSim,
    enabled: u32,
) -> SpumeStatus {
    let r = with_sim_mut(sim, |s| {
        s.sim.set_numerical_guard(bool01(enabled, "enabled")?);
        Ok(())
    });
    finish(sim, r)
}

//! The traverse's energy watch: what in a series row of the energy ledger says that the
//! integration has blown up (energy from nowhere) or that the ledger itself has failed, and
//! what is only the ledger's first-order bookkeeping (DECISIONS.md D11, D18, D32, D36).

use crate::artifact::SeriesRow;

/// The energy watch on one series row of a run with the ledger on: `Some(what)` when the
/// ledger has gone non-finite (the watch could no longer fire: a NaN compares false, which is
/// how a δ = 0 contact's 0/0 once disabled it silently, D32) or when the grains hold more
/// energy than the intruder and the history model gave them, by half the work or more: what
/// an integration blow-up looks like. A residual of the other sign, or a few percent, is
/// bookkeeping (the literal basal rule, for one, zeroes velocities the contact law has used).
/// The excess must also pass 1 % of the energy the packing held at the start (`energy0`): the
/// booking error on dissipating that energy is first order in Δt, and in a nearly quasi-static
/// run (V0 = 0.1 mm/s, W ≈ 10⁻⁹ J after a second) it alone passed half the work, a false alarm
/// (data/validation). And it must pass a quarter of the energy dissipated so far, for the same
/// reason: in a collisional scene the grains dissipate far more than the intruder's work. The
/// granular gas of `data/scenes/gas.toml` (175 grains at 0.1 m/s, Δt = 10⁻⁵ s), whose
/// trajectory is LIGGGHTS's to 10⁻¹⁵ m (`pipeline/check-vs-liggghts.sh`, D36), books 1.9 % of
/// its dissipation as residual at t = 0.013 s: 1.5 times the intruder's work and 1 % of the
/// energy it started with, which stopped it there before this third bound. A blow-up
/// multiplies the stored energy and passes all three at once. Without the ledger the columns
/// are NaN by design and only the state's finiteness and overlap are watched.
pub(super) fn energy_alarm(row: &SeriesRow, energy0: f64, ledger: bool) -> Option<String> {
    if !ledger {
        return None;
    }
    let (n, t) = (row.step, row.t);
    let columns = [
        ("work_intruder", row.work_intruder),
        ("dissipated_contacts", row.dissipated_contacts),
        ("dissipated_basal", row.dissipated_basal),
        ("history_work", row.history_work),
        ("energy_residual", row.energy_residual),
    ];
    if let Some((name, x)) = columns.iter().find(|(_, x)| !x.is_finite()) {
        return Some(format!(
            "the energy ledger's {name} is {x} at step {n} (t = {t:.5} s) while the state is \
             finite: the energy watch cannot run. This is a bookkeeping fault to report; \
             `--set integration.energy_ledger=false` steps the same dynamics without the \
             ledger (a run of its own key)"
        ));
    }
    let dissipated = row.dissipated_contacts + row.dissipated_basal;
    let bound = (0.5 * row.work_intruder)
        .max(0.01 * energy0)
        .max(0.25 * dissipated);
    if row.work_intruder > 1e-9 && -row.energy_residual > bound {
        return Some(format!(
            "energy from nowhere at step {n} (t = {t:.5} s): the grains gained {:.3e} J more \
             than the {:.3e} J of work done on them",
            -row.energy_residual, row.work_intruder
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of a quiet run: 1 mJ of work, most of it dissipated, a small residual.
    fn quiet_row() -> SeriesRow {
        SeriesRow {
            step: 1000,
            t: 0.5,
            work_intruder: 1e-3,
            dissipated_contacts: 6e-4,
            dissipated_basal: 3e-4,
            history_work: 1e-5,
            energy_residual: -2e-5,
            ..SeriesRow::default()
        }
    }

    #[test]
    fn the_energy_watch_passes_a_quiet_row_and_fires_on_energy_from_nowhere() {
        assert_eq!(energy_alarm(&quiet_row(), 1e-4, true), None);
        let blow_up = SeriesRow {
            energy_residual: -0.8e-3,
            ..quiet_row()
        };
        let what = energy_alarm(&blow_up, 1e-4, true).expect("half the work from nowhere");
        assert!(what.contains("energy from nowhere"), "{what}");
    }

    #[test]
    fn the_energy_watch_allows_for_a_gas_dissipating_more_than_the_work() {
        // data/scenes/gas.toml at t = 0.013 s, Δt = 10⁻⁵ s (D36): the residual is 1.9 % of the
        // dissipation, 1.5 times the intruder's work and 1 % of the 1.1×10⁻⁴ J at the start;
        // the first-order booking of the dissipation, not a blow-up.
        let gas = SeriesRow {
            work_intruder: 7.28e-7,
            dissipated_contacts: 5.95e-5,
            dissipated_basal: 0.0,
            history_work: 1.13e-6,
            energy_residual: -1.105e-6,
            ..quiet_row()
        };
        assert_eq!(energy_alarm(&gas, 1.1e-4, true), None);
        // A blow-up of the same gas passes a quarter of what it dissipated.
        let blow_up = SeriesRow {
            energy_residual: -2e-5,
            ..gas
        };
        assert!(energy_alarm(&blow_up, 1.1e-4, true).is_some());
    }

    #[test]
    fn a_non_finite_ledger_stops_the_run_instead_of_silencing_its_watch() {
        // The δ = 0 fault of session 30 (D32): one pair's 0/0 history work made the running
        // sum NaN, and every later `-residual > bound` compared false.
        for nan in [f64::NAN, f64::INFINITY] {
            let row = SeriesRow {
                history_work: nan,
                energy_residual: nan,
                ..quiet_row()
            };
            let what = energy_alarm(&row, 1e-4, true).expect("a NaN ledger is an alarm");
            assert!(
                what.contains("history_work") && what.contains("step 1000"),
                "{what}"
            );
            // Without the ledger the columns are NaN by design, and nothing fires.
            assert_eq!(energy_alarm(&row, 1e-4, false), None);
        }
    }
}

//! Helpers shared by the core's tests.

use sphere_lab_sim::{Scenario, SimError};

/// The field `scenario`'s validation names; panics when it validates.
pub fn rejected(scenario: &Scenario) -> String {
    match scenario.validate() {
        Err(SimError::InvalidParameter { field, .. }) => field,
        other => panic!("expected a rejected field, got {other:?}"),
    }
}

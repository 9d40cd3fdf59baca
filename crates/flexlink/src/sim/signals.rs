//! The signals of a trajectory as its files name them.

use crate::model::FlexibleLink;

/// The state columns of `trajectory.csv`, in its order, as `(name, state index)`:
/// `theta, q, theta_dot, q_dot` (the first mode), then the other modes and their rates.
pub fn state_columns(plant: &FlexibleLink) -> Vec<(String, usize)> {
    let p = plant.n_modes() + 1;
    let names = plant.state_names();
    let mut columns: Vec<(String, usize)> = ["theta", "q", "theta_dot", "q_dot"]
        .into_iter()
        .zip([0, 1, p, p + 1])
        .map(|(n, i)| (n.to_string(), i))
        .collect();
    columns.extend((2..p).chain(p + 2..2 * p).map(|i| (names[i].clone(), i)));
    columns
}

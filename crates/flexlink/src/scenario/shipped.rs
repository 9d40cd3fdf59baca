//! The scenarios built into the binary.

/// The paper's shipped scenarios, by file name.
pub const PAPER_SCENARIOS: [(&str, &str); 3] = [
    (
        "paper_case1.toml",
        include_str!("../../../../scenarios/paper_case1.toml"),
    ),
    (
        "paper_case2.toml",
        include_str!("../../../../scenarios/paper_case2.toml"),
    ),
    (
        "paper_case3.toml",
        include_str!("../../../../scenarios/paper_case3.toml"),
    ),
];

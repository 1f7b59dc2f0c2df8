//! Project chores: `cargo xtask validate` and friends.

fn main() -> anyhow::Result<()> {
    Ok(())
}

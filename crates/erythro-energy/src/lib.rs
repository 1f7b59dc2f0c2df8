//! Placeholder: the erythro-energy crate lands with its issue.

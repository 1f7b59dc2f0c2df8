//! Placeholder: the erythro-integrate crate lands with its issue.

//! Checks that several crates' config validators share.

/// The name of the first field of `fields` whose value is NaN or infinite.
#[must_use]
pub fn first_non_finite<'a>(fields: &[(&'a str, f64)]) -> Option<&'a str> {
    fields
        .iter()
        .find(|(_, v)| !v.is_finite())
        .map(|(name, _)| *name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_first_non_finite_field() {
        assert_eq!(first_non_finite(&[("a", 1.0), ("b", -2.0)]), None);
        let fields = [("a", 1.0), ("b", f64::NAN), ("c", f64::INFINITY)];
        assert_eq!(first_non_finite(&fields), Some("b"));
        assert_eq!(first_non_finite(&[("c", f64::NEG_INFINITY)]), Some("c"));
    }
}

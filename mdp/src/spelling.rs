//! One table of spellings per unit enum, so its `as_str`, `FromStr` and `Display` cannot drift
//! apart (the CLI flags, the JSON documents and the error messages all use it).

/// Implements `as_str`, `FromStr` and `Display` for a unit enum from one table of its CLI /
/// JSON spellings. A parse error is `$make($field, reason)`, the reason listing the spellings.
///
/// ```
/// #[derive(Debug, Clone, Copy, PartialEq)]
/// enum Side { Left, Right }
/// mogt_mdp::spelled_enum!(Side, mogt_mdp::MdpError, mogt_mdp::MdpError::invalid, "side",
///     { Left => "left", Right => "right" });
/// assert_eq!("right".parse::<Side>().unwrap(), Side::Right);
/// assert_eq!(Side::Left.to_string(), "left");
/// assert!("up".parse::<Side>().unwrap_err().to_string().contains("left, right"));
/// ```
#[macro_export]
macro_rules! spelled_enum {
    ($ty:ident, $err:ty, $make:path, $field:literal,
     { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// The CLI / JSON spelling.
            #[must_use]
            pub fn as_str(self) -> &'static str {
                match self {
                    $(Self::$variant => $name,)+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $err;
            fn from_str(s: &str) -> std::result::Result<Self, $err> {
                match s {
                    $($name => Ok(Self::$variant),)+
                    other => Err($make(
                        $field,
                        format!(
                            "`{}` is not one of: {}",
                            $crate::json::excerpt(other),
                            [$($name),+].join(", ")
                        ),
                    )),
                }
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

//! The table form of the scalar settings: one entry per setting, written
//! once, from which [`settings_table!`] makes the raw section's field (its
//! documentation and type), its fallback value and its range checks.
//!
//! An entry reads
//!
//! ```text
//! /// Documentation.
//! key: Type = fallback, [lo, hi] "why", [lo2, hi2] "why2";
//! ```
//!
//! with zero or more range checks, run in order; the bounds may name the
//! raw file (`r`, as the table's `given` line calls it) for a setting
//! bounded by another. A failed check is [`ConfigError::Invalid`] naming
//! the field `section.key`, the value and its `why`.

use super::error::ConfigError;

/// `v` if it is finite and in `[lo, hi]`, else the error naming `field`
/// with `why`.
pub(super) fn range(
    field: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    why: &'static str,
) -> Result<f64, ConfigError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(v)
    } else {
        Err(ConfigError::Invalid {
            field,
            value: v,
            why,
        })
    }
}

/// From one table of sections (`[section] RawName { entries }`, see the
/// module documentation): per section its raw serde struct (unknown
/// fields denied, every field required), `fallback()` (every entry's
/// fallback value) and `check_ranges(r)` (every entry's range checks, in
/// the table's order).
macro_rules! settings_table {
    (
        given $r:ident: $Root:ty;
        $(
            $(#[$section_attr:meta])*
            [$section:ident] $Raw:ident {
                $(
                    $(#[$field_attr:meta])*
                    $key:ident: $ty:ty = $fallback:expr $(, [$lo:expr, $hi:expr] $why:expr)*;
                )*
            }
        )*
    ) => {
        $(
            $(#[$section_attr])*
            #[derive(serde::Deserialize)]
            #[serde(deny_unknown_fields)]
            pub struct $Raw {
                $(
                    $(#[$field_attr])*
                    pub $key: $ty,
                )*
            }

            impl $Raw {
                /// Every setting at its fallback value (the unreachable
                /// default of a shipped file that fails).
                #[cold]
                pub(super) fn fallback() -> Self {
                    Self {
                        $($key: $fallback,)*
                    }
                }

                /// Every range check of the section, in the table's order
                /// (the bounds may read the whole file).
                pub(super) fn check_ranges(&self, $r: &$Root) -> Result<(), ConfigError> {
                    let _ = $r;
                    $($(
                        $crate::config::table::range(
                            concat!(stringify!($section), ".", stringify!($key)),
                            f64::from(self.$key),
                            $lo,
                            $hi,
                            $why,
                        )?;
                    )*)*
                    Ok(())
                }
            }
        )*
    };
}

pub(super) use settings_table;

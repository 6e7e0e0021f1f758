//! Typed quantities: `5deg`, `20 km/h`, bare SI numbers, and clear errors.

use dicycle::units::{Dim, parse};

#[test]
fn angles_speeds_and_friends() {
    assert_eq!(parse("5deg", Dim::Angle).unwrap(), 5f64.to_radians());
    assert_eq!(parse("5 deg", Dim::Angle).unwrap(), 5f64.to_radians());
    assert_eq!(parse("0.24", Dim::Angle).unwrap(), 0.24);
    assert_eq!(parse("0.24rad", Dim::Angle).unwrap(), 0.24);
    assert_eq!(parse("-15°", Dim::Angle).unwrap(), (-15f64).to_radians());
    // 20 km/h is exactly 20/3.6 m/s, the double nearest it.
    assert_eq!(parse("20 km/h", Dim::Speed).unwrap(), 20.0 / 3.6);
    assert_eq!(parse("20km/h", Dim::Speed).unwrap(), 20.0 / 3.6);
    assert_eq!(parse("0.3kN", Dim::Force).unwrap(), 300.0);
    assert_eq!(parse("500ms", Dim::Time).unwrap(), 0.5);
    assert_eq!(parse("1e-6", Dim::Plain).unwrap(), 1e-6);
    assert_eq!(parse("150cm", Dim::Length).unwrap(), 1.5);
}

#[test]
fn errors_name_the_text_and_the_dimension() {
    let e = parse("abc", Dim::Angle).unwrap_err().to_string();
    assert!(
        e.contains("\"abc\"") && e.contains("angle") && e.contains("5deg"),
        "{e}"
    );
    let e = parse("5 furlongs", Dim::Length).unwrap_err().to_string();
    assert!(e.contains("length"), "{e}");
    assert!(
        parse("5deg", Dim::Force).is_err(),
        "a force is not an angle"
    );
    assert!(parse("", Dim::Angle).is_err());
}

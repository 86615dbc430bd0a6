//! The steps' postconditions on the synthetic fixture.

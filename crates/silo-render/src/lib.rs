//! silo-render

//! silo-analysis

//! Checks a modelDescription.xml against a model's variable table (to do).

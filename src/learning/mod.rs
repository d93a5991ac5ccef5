//! Learning from demonstration: the demonstration format, GMM fitting by EM, GMR.

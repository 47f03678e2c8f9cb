//! Signal processing: Butterworth filters, derivatives, spectrum, delay estimation.

"""Work budget of one simulated trial, in sensor samples (no imports: the command line
states it in its help without loading the bench or the study schema)."""

#: sensor samples one trial may take: (t_max_s + 30 s of bench margin) × sample_rate_hz
MAX_SAMPLES_PER_TRIAL = 200_000


def trial_samples(t_max_s: float, sample_rate_hz: float) -> int:
    """Upper estimate of the sensor samples of one trial (the bench's own margin is
    200 sample periods + 30 s past ``t_max_s``)."""
    return int((t_max_s + 30.0) * sample_rate_hz) + 200

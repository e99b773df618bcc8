"""State estimation on the sensors' samples: an error-state EKF (:mod:`.ekf`), a complementary
filter (:mod:`.complementary`), and a controller flown on the estimate (:mod:`.onboard`)."""

from .complementary import ComplementaryFilter
from .ekf import ErrorStateEkf, Estimate
from .onboard import ESTIMATORS, EstimatedPolicy, fly_on_estimate, make_estimator

__all__ = ["ESTIMATORS", "ComplementaryFilter", "ErrorStateEkf", "EstimatedPolicy", "Estimate", "fly_on_estimate",
           "make_estimator"]

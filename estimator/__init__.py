"""triadcal.estimator: models, simulator and estimators (numpy, scipy, filterpy; never Qt, a plugin or the app)."""
from triadcal import require_import_root

require_import_root(__name__)

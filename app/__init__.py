"""triadcal.app: the window, the command line, the session engine, recordings, reports and the history."""
from triadcal import require_import_root

require_import_root(__name__)

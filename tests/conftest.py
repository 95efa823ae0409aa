import warnings

warnings.filterwarnings("ignore", message="to-Python converter for", category=RuntimeWarning)

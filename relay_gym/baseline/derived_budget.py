"""placeholder"""
def derived_budget(config, R):
    raise NotImplementedError
def derived_budget_coefficients(config):
    raise NotImplementedError

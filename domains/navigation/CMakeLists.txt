# filled by the navigation domain

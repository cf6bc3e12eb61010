"""The main job's four studies (issue 29 item 4): what each adds to its
sweep's results beyond whatif_collect. Filled in below."""


def finish(spec, doc, out):
    return None
